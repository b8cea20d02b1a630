"""Every JSON example in the documentation validates against the JSON
Schema the server publishes at /schema/v1.json.

Examples are the ```json blocks of README.md and docs/*.md and the bodies
of their `curl --json`, `grpcurl -d` and NDJSON `printf` lines. A block
that is a fragment (`"search": {...}` without braces) is validated key by
key against the bodies that have that key; `{}`, or an object with a
`"..."` key, stands for an elided object. A request sent to a route is validated as that route's request.

Usage: doc_examples.py SCHEMA_URL FILE...
"""

import json
import re
import sys
import urllib.request

import jsonschema

ROUTES = {
    "/v1/evaluate": "EvaluateRequest",
    "/v1/plan": "PlanRequest",
    "/v1/optimise": "OptimiseRequest",
    "/v1/design": "DesignRequest",
    "Planner/Evaluate": "EvaluateRequest",
    "Planner/Plan": "PlanRequest",
    "Planner/Optimise": "OptimiseRequest",
    "Planner/Design": "DesignRequest",
    "op=evaluate": "EvaluateRequest",
    "op=plan": "PlanRequest",
    "op=optimise": "OptimiseRequest",
    "op=design": "DesignRequest",
}


def elided_only(error):
    """Whether `error` only says an elided `{}` lacks required keys."""
    if error.validator == "required" and error.instance == {}:
        return True
    if error.validator in ("oneOf", "anyOf") and error.context:
        branches = {}
        for e in error.context:
            branches.setdefault(e.relative_schema_path[0], []).append(e)
        return any(all(elided_only(e) for e in es) for es in branches.values())
    return False


def elide(value):
    """Objects with a `"..."` key become `{}`: elided, as the docs mean."""
    if isinstance(value, dict):
        return {} if "..." in value else {k: elide(v) for k, v in value.items()}
    if isinstance(value, list):
        return [elide(v) for v in value]
    return value


def problems(schema, pointer, instance):
    sub = {"$defs": schema["$defs"], "$ref": pointer}
    validator = jsonschema.Draft202012Validator(sub)
    return [e for e in validator.iter_errors(instance) if not elided_only(e)]


def check(schema, bodies, value):
    """The errors of `value` as the first body of `bodies` it suits."""
    best = None
    for body in bodies:
        errs = problems(schema, f"#/$defs/{body}", value)
        if not errs:
            return []
        if best is None or len(errs) < len(best):
            best = errs
    return best


def check_fragment(schema, bodies, fragment):
    errors = []
    for key, value in fragment.items():
        owners = [b for b in bodies if key in schema["$defs"][b].get("properties", {})]
        if not owners:
            errors.append(f"no body has a field {key!r}")
            continue
        if all(problems(schema, f"#/$defs/{b}/properties/{key}", value) for b in owners):
            errs = problems(schema, f"#/$defs/{owners[0]}/properties/{key}", value)
            errors += [f"{key}: {e.message}" for e in errs]
    return errors


def examples(path):
    text = open(path, encoding="utf-8").read()
    for m in re.finditer(r"```json\n(.*?)```", text, re.S):
        yield text[: m.start()].count("\n") + 1, m.group(1), None
    # Shell lines, continuation lines joined.
    joined = re.sub(r"\\\n\s*", " ", text)
    for line in joined.splitlines():
        if not re.search(r"\b(curl|grpcurl|printf|echo)\b", line):
            continue
        target = next((v for k, v in ROUTES.items() if k in line), None)
        for body in re.findall(r"'(\{.*?\})'", line):
            n = text.find(body)
            yield text[:n].count("\n") + 1, body, target or "any"


def main():
    url, files = sys.argv[1], sys.argv[2:]
    schema = json.load(urllib.request.urlopen(url))
    bodies = [r["$ref"].rsplit("/", 1)[1] for r in schema["anyOf"]]
    count, failures = 0, []
    for path in files:
        for line, block, target in examples(path):
            count += 1
            where = f"{path}:{line}"
            try:
                value = elide(json.loads(block))
                errs = check(schema, [target] if target not in (None, "any") else bodies, value)
                errs = [f"{'/'.join(map(str, e.absolute_path))}: {e.message}" for e in errs]
            except json.JSONDecodeError:
                try:
                    fragment = elide(json.loads("{" + block + "}"))
                except json.JSONDecodeError as e:
                    failures.append(f"{where}: not JSON: {e}")
                    continue
                errs = check_fragment(schema, bodies, fragment)
            if errs:
                failures.append(f"{where}: " + "; ".join(errs[:5]))
    for f in failures:
        print("FAIL", f)
    print(f"{count} JSON examples in {len(files)} files, {len(failures)} invalid")
    if count == 0 or failures:
        sys.exit(1)


if __name__ == "__main__":
    main()
