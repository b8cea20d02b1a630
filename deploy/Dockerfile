# syntax=docker/dockerfile:1
# gaitplan serve: HTTP on 8080, gRPC on 50051 (docs/service.md).
#
#   docker build -f deploy/Dockerfile -t gaitplan:0.1.0 .
#   docker run --rm --read-only -p 8080:8080 -p 50051:50051 gaitplan:0.1.0
#
# deploy/container-check.sh builds the runtime stage below from the same
# release binary with podman in CI and runs it; keep the two in step (a test
# in tests/deploy.rs compares them).

# ---- builder: the release binary and the files it needs at run time
# The toolchain this is tested with (the locked crates need at least 1.89).
FROM rust:1.95-bookworm AS builder
WORKDIR /src

# Dependency layer: only the manifests, the build script and the protobuf
# files, with empty targets, so a source change does not rebuild the crates.
COPY Cargo.toml Cargo.lock build.rs ./
COPY proto proto
COPY benches benches
RUN mkdir src && echo 'fn main() {}' > src/main.rs && touch src/lib.rs \
 && cargo build --release --locked --bin gaitplan \
 && rm -rf src

COPY src src
# The viewer's page, compiled into the binary (src/service/viewer.rs).
COPY assets assets
# COPY keeps the context's modification times: make cargo rebuild the crate.
RUN touch src/main.rs src/lib.rs
RUN cargo build --release --locked --bin gaitplan
COPY deploy/rootfs.sh deploy/rootfs.sh
RUN deploy/rootfs.sh target/release/gaitplan /rootfs

# ---- runtime: the binary, its shared libraries and the loader; no shell
FROM scratch
COPY --from=builder /rootfs/ /
USER 10001:10001
ENV GAITPLAN_HTTP=0.0.0.0:8080 \
    GAITPLAN_GRPC=0.0.0.0:50051 \
    GAITPLAN_JSON_LOGS=true
EXPOSE 8080 50051
HEALTHCHECK --interval=10s --timeout=3s --start-period=5s --retries=3 \
  CMD ["/usr/local/bin/gaitplan", "probe", "--path", "/readyz"]
STOPSIGNAL SIGTERM
ENTRYPOINT ["/usr/local/bin/gaitplan"]
CMD ["serve"]
