"""Checks the reports of `fours report` with a strict HTML5 parser (html5lib from PyPI): each
page parses without a single error, and every figure its Markdown twin names is a PNG in the
page. Usage: check_reports.py DIR...: each DIR holds a study's report.html and report.md."""

import base64
import pathlib
import re
import sys

import html5lib


def check(folder):
    html = (folder / "report.html").read_text(encoding="utf-8")
    md = (folder / "report.md").read_text(encoding="utf-8")
    parser = html5lib.HTMLParser(strict=True)
    doc = parser.parse(html)  # raises on the first parse error
    images = [e.get("src") for e in doc.iter("{http://www.w3.org/1999/xhtml}img")]
    named = re.findall(r"^!\[[^\]]*\]\(([^)]+)\)", md, re.M)
    assert named, f"{folder}: no figures"
    assert len(images) == len(named), (len(images), len(named))
    for src, name in zip(images, named):
        data = base64.b64decode(src.split(",", 1)[1])
        assert data.startswith(b"\x89PNG"), f"{folder}: {name} is not a PNG"
        assert data == (folder / name).read_bytes(), f"{folder}: {name} differs from the file"
    tables = len(list(doc.iter("{http://www.w3.org/1999/xhtml}table")))
    assert tables >= 2, f"{folder}: {tables} tables"
    return len(named), tables


def main(folders):
    for f in folders:
        figures, tables = check(pathlib.Path(f))
        print(f"ok report {f}: valid HTML5, {figures} figures embedded, {tables} tables")
    assert folders, "no reports"


if __name__ == "__main__":
    main(sys.argv[1:])
