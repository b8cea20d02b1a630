"""Python's own HTTP client, which writes the whole body before it reads,
gets the 413 of a 64 MiB upload (lingering close, docs/reliability.md)
instead of a connection reset, with and without `Expect: 100-continue`.

Usage: http_client.py HOST:PORT
"""

import http.client
import json
import sys

host, port = sys.argv[1].rsplit(":", 1)
body = b" " * (64 << 20)
for headers in [{}, {"Expect": "100-continue"}]:
    conn = http.client.HTTPConnection(host, int(port), timeout=60)
    conn.request("POST", "/v1/evaluate", body=body, headers={"Content-Type": "application/json", **headers})
    r = conn.getresponse()
    answer = json.loads(r.read())
    assert (r.status, answer["error"]["code"]) == (413, "too_large"), (r.status, answer)
    conn.close()
print("http.client: 64 MiB uploads answered 413, with and without Expect: 100-continue")
