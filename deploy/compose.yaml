# A local try: podman compose -f deploy/compose.yaml up --build
# (or docker compose). HTTP on localhost:8080, gRPC on localhost:50051.
name: gaitplan
services:
  gaitplan:
    build:
      context: ..
      dockerfile: deploy/Dockerfile
    image: gaitplan:0.1.0
    command: ["serve"]
    ports:
      - "8080:8080"
      - "50051:50051"
    environment:
      GAITPLAN_HTTP: "0.0.0.0:8080"
      GAITPLAN_GRPC: "0.0.0.0:50051"
      GAITPLAN_SHUTDOWN_DELAY: "0s"
      GAITPLAN_DRAIN_TIMEOUT: "20s"
      GAITPLAN_JSON_LOGS: "true"
    read_only: true
    user: "10001:10001"
    cap_drop: [ALL]
    security_opt: ["no-new-privileges:true"]
    # Longer than GAITPLAN_DRAIN_TIMEOUT.
    stop_grace_period: 25s
    healthcheck:
      test: ["CMD", "/usr/local/bin/gaitplan", "probe", "--path", "/readyz"]
      interval: 10s
      timeout: 3s
      start_period: 5s
      retries: 3
    restart: unless-stopped
