#!/usr/bin/python3
"""Validate a settle verify report.json against verify/report.schema.json (python3-jsonschema).

    tests/validate_report.py SCHEMA REPORT.json
"""
import json
import sys

import jsonschema


def main():
    schema = json.load(open(sys.argv[1], encoding="utf-8"))
    report = json.load(open(sys.argv[2], encoding="utf-8"))
    jsonschema.Draft202012Validator.check_schema(schema)
    errors = sorted(jsonschema.Draft202012Validator(schema).iter_errors(report), key=lambda e: list(e.path))
    for e in errors:
        print(f"{'/'.join(str(p) for p in e.path)}: {e.message}")
    if errors:
        sys.exit(1)
    print("valid")


main()
