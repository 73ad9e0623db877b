#!/usr/bin/env python3
"""Every relative link of the README, the scenarios' README and the pages under docs/ leads to a
file that exists, and a link to a section (`page.md#a-title`) to a heading of that page (GitHub's
and MyST's anchors: the title in lower case, punctuation dropped, spaces as hyphens). Web links
are not followed (no network in tests). Also: no page speaks of the project's own history (an
issue number, a date of a rerun).

usage: check_links.py SOURCE_DIR
"""
import glob
import os
import re
import sys

LINK = re.compile(r"(?<!!)\[[^\]]*\]\(([^)\s]+)\)|!\[[^\]]*\]\(([^)\s]+)\)")


def anchors(path):
    out, fence = set(), False
    for line in open(path, encoding="utf-8"):
        if line.startswith("```"):
            fence = not fence
        m = re.match(r"#{1,6} (.*)", line)
        if m and not fence:
            title = re.sub(r"[^\w\- ]", "", m.group(1).strip().lower().replace("`", ""))
            out.add(title.replace(" ", "-"))
    return out


def main(src):
    pages = [os.path.join(src, "README.md"), os.path.join(src, "scenarios", "README.md")]
    pages += sorted(glob.glob(os.path.join(src, "docs", "**", "*.md"), recursive=True))
    bad, checked = [], 0
    for page in pages:
        text = open(page, encoding="utf-8").read()
        text = re.sub(r"```.*?```", "", text, flags=re.S)  # code blocks hold no links
        for m in LINK.finditer(text):
            target = m.group(1) or m.group(2)
            if re.match(r"[a-z]+:", target):
                continue
            path, _, anchor = target.partition("#")
            full = os.path.normpath(os.path.join(os.path.dirname(page), path)) if path else page
            checked += 1
            rel = os.path.relpath(page, src)
            if not os.path.exists(full):
                bad.append(f"{rel}: link to {target}: no such file")
            elif anchor and full.endswith(".md") and anchor not in anchors(full):
                bad.append(f"{rel}: link to {target}: no such section in {os.path.relpath(full, src)}")
    history = re.compile(r"\bissues?\s+#?[0-9]+|\b20[0-9]{2}-[0-9]{2}-[0-9]{2}\b", re.I)
    for page in pages + sorted(glob.glob(os.path.join(src, "scenarios", "*.yaml"))):
        for m in history.finditer(open(page, encoding="utf-8").read()):
            bad.append(f"{os.path.relpath(page, src)}: '{m.group(0)}': the docs are for users, "
                       "not the project's history")
    # Every test a page cites by name (`Suite.Name`) exists: a GoogleTest TEST(Suite, Name) or
    # a ctest add_test(NAME Suite.Name...) of tests/.
    sources = ""
    for path in glob.glob(os.path.join(src, "tests", "**", "*"), recursive=True):
        if path.endswith((".cc", ".txt")):
            sources += open(path, encoding="utf-8", errors="replace").read()
    known = set(re.findall(r"TEST(?:_F|_P)?\((\w+), (\w+)\)", sources))
    known = {f"{a}.{b}" for a, b in known} | set(re.findall(r"NAME ([\w.]+)", sources))
    cited = 0
    for page in pages:
        for m in re.finditer(r"`([A-Z]\w+\.[A-Z]\w+)(?:\.\w+)?`", open(page, encoding="utf-8").read()):
            name = m.group(1)
            if name.split(".")[0] in ("XMR", "BM"):
                continue
            cited += 1
            if name not in known and not any(k.startswith(name + ".") for k in known):
                bad.append(f"{os.path.relpath(page, src)}: cites the test {name}, which does not exist")
    print(f"{cited} citations of tests checked")
    for b in bad:
        print("FAIL:", b)
    print(f"{len(pages)} pages, {checked} relative links, {len(bad)} broken")
    return 1 if bad or checked < 50 else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1]))
