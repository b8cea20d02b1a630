"""A real gRPC client outside Rust: Python grpcio, with stubs generated from
proto/ by grpcio-tools, calls every Planner method, health and reflection
of a running `gaitplan serve`, and decodes the google.rpc.Status details of
its errors (grpcio-status).

Usage: grpc_client.py STUBS_DIR HOST:PORT
"""

import sys

sys.path.insert(0, sys.argv[1])

import grpc  # noqa: E402
from google.rpc import error_details_pb2  # noqa: E402
from grpc_health.v1 import health_pb2, health_pb2_grpc  # noqa: E402
from grpc_reflection.v1alpha import reflection_pb2, reflection_pb2_grpc  # noqa: E402
from grpc_status import rpc_status  # noqa: E402

from gaitplan.v1 import planner_pb2 as pb  # noqa: E402
from gaitplan.v1 import planner_pb2_grpc  # noqa: E402

TIMEOUT = 60


def hip(x_sd, x_ed):
    return pb.HipInput(x_sd=x_sd, x_ed=x_ed)


def details(error):
    """(code, ErrorInfo, [(field, description)]) of a failed call."""
    status = rpc_status.from_call(error)
    assert status is not None, f"no google.rpc.Status details: {error}"
    assert status.code == error.code().value[0]
    assert status.message == error.details()
    info, violations = None, []
    for any_ in status.details:
        if any_.Is(error_details_pb2.ErrorInfo.DESCRIPTOR):
            info = error_details_pb2.ErrorInfo()
            any_.Unpack(info)
        elif any_.Is(error_details_pb2.BadRequest.DESCRIPTOR):
            bad = error_details_pb2.BadRequest()
            any_.Unpack(bad)
            violations += [(v.field, v.description) for v in bad.field_violations]
    assert info is not None, "an ErrorInfo detail"
    metadata = dict(error.trailing_metadata())
    assert metadata["gaitplan-error-code"] == info.reason, metadata
    return error.code(), info, violations


def expect_error(call, request, code, reason, field):
    try:
        call(request, timeout=TIMEOUT)
    except grpc.RpcError as e:
        got_code, info, violations = details(e)
        assert got_code == code, (got_code, code)
        assert (info.reason, info.domain) == (reason, "gaitplan"), info
        assert [f for f, _ in violations] == ([field] if field else []), violations
        assert all(d == e.details() for _, d in violations)
        return
    raise AssertionError(f"{reason}: the call succeeded")


def main():
    channel = grpc.insecure_channel(sys.argv[2])
    planner = planner_pb2_grpc.PlannerStub(channel)

    r = planner.Evaluate(pb.EvaluateRequest(hip=hip(0.12, 0.33)), timeout=TIMEOUT)
    assert r.HasField("margin") and r.margin.min_kind, r
    print(f"Evaluate: margin {r.margin.min:.4f} m")

    r = planner.Plan(pb.PlanRequest(search=pb.SearchInput(resolution=0.05)), timeout=TIMEOUT)
    assert r.search.evaluated > 0 and r.HasField("hip"), r.search
    print(f"Plan: best ({r.hip.x_sd:.3f}, {r.hip.x_ed:.3f}) of {r.search.evaluated} points")

    r = planner.Optimise(
        pb.OptimiseRequest(preset="paper-fig7", knots_per_phase=2, max_iterations=5),
        timeout=TIMEOUT,
    )
    assert r.HasField("margin") and r.margin.min_kind, r
    print(f"Optimise: margin {r.margin.min:.4f} m")

    items = list(
        planner.EvaluateBatch(
            iter([pb.EvaluateRequest(hip=hip(0.12, 0.33)), pb.EvaluateRequest()]),
            timeout=TIMEOUT,
        )
    )
    assert [i.index for i in items] == [0, 1], items
    assert items[0].HasField("response") and items[1].HasField("error"), items
    assert (items[1].error.code, items[1].error.field) == ("invalid_field", "hip"), items[1]
    plans = list(
        planner.PlanBatch(iter([pb.PlanRequest(search=pb.SearchInput(resolution=0.05))] * 2), timeout=TIMEOUT)
    )
    assert [p.index for p in plans] == [0, 1] and all(p.HasField("response") for p in plans)
    print(f"EvaluateBatch, PlanBatch: {len(items)} and {len(plans)} items in order")

    expect_error(planner.Evaluate, pb.EvaluateRequest(), grpc.StatusCode.INVALID_ARGUMENT, "invalid_field", "hip")
    expect_error(
        planner.Evaluate,
        pb.EvaluateRequest(preset="paper-fig9", hip=hip(0.12, 0.33)),
        grpc.StatusCode.INVALID_ARGUMENT,
        "invalid_field",
        "preset",
    )
    expect_error(
        planner.Evaluate,
        pb.EvaluateRequest(hip=hip(5.0, 0.33)),
        grpc.StatusCode.FAILED_PRECONDITION,
        "unreachable",
        "hip",
    )
    expect_error(
        planner.Plan,
        pb.PlanRequest(search=pb.SearchInput(resolution=0.05, x_sd=[3, 3.1], x_ed=[3, 3.1])),
        grpc.StatusCode.FAILED_PRECONDITION,
        "no_feasible_point",
        None,
    )
    print("errors: ErrorInfo, BadRequest and metadata decoded")

    health = health_pb2_grpc.HealthStub(channel)
    for service in ["", "gaitplan.v1.Planner"]:
        r = health.Check(health_pb2.HealthCheckRequest(service=service), timeout=TIMEOUT)
        assert r.status == health_pb2.HealthCheckResponse.SERVING, (service, r)
    print("health: SERVING")

    reflection = reflection_pb2_grpc.ServerReflectionStub(channel)
    answers = list(
        reflection.ServerReflectionInfo(
            iter(
                [
                    reflection_pb2.ServerReflectionRequest(list_services=""),
                    reflection_pb2.ServerReflectionRequest(file_containing_symbol="gaitplan.v1.Planner"),
                ]
            ),
            timeout=TIMEOUT,
        )
    )
    names = {s.name for s in answers[0].list_services_response.service}
    assert {"gaitplan.v1.Planner", "grpc.health.v1.Health"} <= names, names
    assert answers[1].file_descriptor_response.file_descriptor_proto, answers[1]
    print(f"reflection: {sorted(names)}")


if __name__ == "__main__":
    main()
