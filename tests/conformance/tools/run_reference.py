#!/usr/bin/env python3
"""Run reference.py over every manifest file; write reference.jsonl (paths relative to files/)."""
import json, subprocess, sys
C = '/work/conformance'
files = [x['file'] for x in json.load(open(C + '/manifest.json'))]
with open(C + '/reference.jsonl', 'w') as out:
    subprocess.run([C + '/venv/bin/python', C + '/reference.py'] + files, cwd=C + '/files', stdout=out, check=True)
