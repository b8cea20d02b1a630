# buf (https://buf.build) configuration of the gRPC contract under proto/,
# checked in CI by ci/contracts.sh: `buf lint` and `buf breaking` against
# the previous commit's proto.
version: v2
modules:
  - path: proto
lint:
  use:
    - STANDARD
  except:
    # The service is gaitplan.v1.Planner: its name is in every method path
    # clients call (/gaitplan.v1.Planner/Evaluate); a "Service" suffix
    # would break all of them.
    - SERVICE_SUFFIX
    # The batch streams take the unary calls' own request messages, one per
    # item, and answer an item message (index + response or error): the
    # same request shape for one call or many is the contract
    # (docs/api.md), so requests are shared and items are not *Response.
    - RPC_REQUEST_RESPONSE_UNIQUE
    - RPC_REQUEST_STANDARD_NAME
    - RPC_RESPONSE_STANDARD_NAME
breaking:
  use:
    # Wire and source compatibility of generated code, file by file.
    - FILE
