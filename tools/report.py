#!/usr/bin/python3
"""blastfield report DIR [options]: the engineering blast-vibration report of a finished run.
The code is the package tools/report/ beside this file; docs/report.md describes the report.
usage: tools/report.py DIR [--standard gb6722|usbm|din4150|all] [--structure TYPE]
       [--rock-type hard|medium|soft] [--output FILE_STEM] [--no-pdf] [--sac]"""
import os
import sys

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))
# This script is tools/report.py and the package is tools/report/: a package wins the name.
from report import cli  # noqa: E402

if __name__ == "__main__":
    sys.exit(cli.run(sys.argv[1:]))
