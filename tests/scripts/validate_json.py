"""Validates JSON documents against a JSON Schema with the `jsonschema`
package (an independent validator). Usage: validate_json.py SCHEMA DOC..."""
import json
import sys

import jsonschema

schema = json.load(open(sys.argv[1]))
jsonschema.Draft202012Validator.check_schema(schema)
validator = jsonschema.Draft202012Validator(schema)
bad = 0
for path in sys.argv[2:]:
    for err in validator.iter_errors(json.load(open(path))):
        print(f"{path}: {err.json_path}: {err.message}")
        bad += 1
sys.exit(1 if bad else 0)
