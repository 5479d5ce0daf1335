#!/usr/bin/env python3
"""Applies artpilot's own edits (scripts/torcs-patches/*.edit) to a TORCS 1.3.7 source tree.

usage: apply.py source|prefix DIR EDIT_FILE...          apply the edits of that tree, or say they are there
       apply.py --check source|prefix DIR EDIT_FILE...  exit 1 unless every such edit is in DIR

An edit file holds no TORCS source. It names each place by identifiers and adds its own lines:

    # comment lines: what the patch changes and why
    edit NAME
      tree      source | prefix   (optional, default source: the TORCS source tree, or the install)
      file      PATH              (relative to that tree)
      function  IDENT             (optional: the edit stays inside this function's body)
      after     TOKEN             (optional, repeatable: move past the first line with TOKEN)
      at        TOKEN             (the target line: the first line with TOKEN after the above)
      insert-before | insert-after   (then the added lines, indented, up to `end`)
      prefix    TEXT              (TEXT is put in front of the target line's code)
      replace   OLD => NEW        (the first OLD of the target line becomes NEW)
    end

A TOKEN is matched as written, with word boundaries at its ends when they are identifier
characters. Every added line carries the marker `artpilot:PATCH/NAME@HASH` in a comment, so a
rerun sees what is applied: the same marker means done; the same edit with another hash means
that the tree holds an older version of it (the caller then rebuilds from a clean tree).
"""
import hashlib
import os
import re
import sys


class EditError(Exception):
    """An edit that cannot be parsed or placed."""


def token_re(token):
    pat = re.escape(token)
    if re.match(r"\w", token):
        pat = r"\b" + pat
    if re.search(r"\w$", token):
        pat = pat + r"\b"
    return re.compile(pat)


def parse(path):
    """The edits of one edit file, as dicts."""
    patch = os.path.basename(path).rsplit(".", 1)[0]
    edits, cur, body = [], None, None
    with open(path, encoding="utf-8") as f:
        lines = f.read().split("\n")
    for no, raw in enumerate(lines, 1):
        where = f"{path}:{no}"
        if body is not None:
            if raw.strip() == "end":
                cur["lines"] = body
                body = None
                edits.append(cur)
                cur = None
            else:
                body.append(raw[4:] if raw.startswith("    ") else raw.strip())
            continue
        line = raw.strip()
        if not line or line.startswith("#"):
            continue
        word, _, rest = line.partition(" ")
        rest = rest.strip()
        if word == "edit":
            if cur is not None:
                raise EditError(f"{where}: edit {rest}: the previous edit has no `end`")
            cur = {"patch": patch, "name": rest, "after": [], "where": where}
        elif cur is None:
            raise EditError(f"{where}: `{word}` outside an edit")
        elif word in ("tree", "file", "function", "at"):
            cur[word] = rest
        elif word == "after":
            cur["after"].append(rest)
        elif word in ("insert-before", "insert-after"):
            cur["op"] = word
            body = []
        elif word == "prefix":
            cur["op"] = "prefix"
            cur["lines"] = [rest]
        elif word == "replace":
            old, sep, new = rest.partition(" => ")
            if not sep or not old:
                raise EditError(f"{where}: replace needs `OLD => NEW`")
            cur["op"] = "replace"
            cur["lines"] = [old, new]
        elif word == "end":
            edits.append(cur)
            cur = None
        else:
            raise EditError(f"{where}: unknown key `{word}`")
    if cur is not None or body is not None:
        raise EditError(f"{path}: the last edit has no `end`")
    for e in edits:
        e.setdefault("tree", "source")
        if e["tree"] not in ("source", "prefix"):
            raise EditError(f"{e['where']}: edit {e['name']}: tree must be source or prefix")
        for k in ("file", "at", "op", "lines"):
            if k not in e:
                raise EditError(f"{e['where']}: edit {e['name']} has no `{k}`")
        digest = hashlib.sha256(repr((e["file"], e.get("function"), e["after"], e["at"], e["op"],
                                      e["lines"])).encode()).hexdigest()[:8]
        e["id"] = f"artpilot:{e['patch']}/{e['name']}"
        e["marker"] = f"{e['id']}@{digest}"
    return edits


def comment(path, text):
    if path.endswith((".c", ".cpp", ".h")):
        return f"/* {text} */"
    return f"# {text}"


def function_span(lines, name):
    """(first body line, last body line) of the definition of function `name`."""
    head = re.compile(r"^\s*(?:[\w:*&<>\"]+\s+)*\**" + re.escape(name) + r"\s*\([^;]*$")
    for i, l in enumerate(lines):
        if head.match(l) and not re.match(r"^\s*(return|if|while|for|switch|else)\b", l):
            depth, opened = 0, None
            for j in range(i, len(lines)):
                if "artpilot:" in lines[j]:
                    continue  # our own lines: their braces pair up among themselves
                depth += lines[j].count("{") - lines[j].count("}")
                if opened is None and "{" in lines[j]:
                    opened = j
                if opened is not None and depth == 0:
                    return opened, j
            break
    raise EditError(f"no definition of function {name}")


def place(lines, e):
    """Index of the target line of edit `e`."""
    lo, hi = 0, len(lines) - 1
    if e.get("function"):
        lo, hi = function_span(lines, e["function"])
    for tok in e["after"]:
        r = token_re(tok)
        for i in range(lo, hi + 1):
            if r.search(lines[i]):
                lo = i + 1
                break
        else:
            raise EditError(f"{e['where']}: `after {tok}` not found")
    r = token_re(e["at"])
    for i in range(lo, hi + 1):
        if r.search(lines[i]):
            return i
    raise EditError(f"{e['where']}: `at {e['at']}` not found")


def apply(tree, e, check_only):
    path = os.path.join(tree, e["file"])
    with open(path, encoding="latin-1") as f:
        text = f.read()
    if e["marker"] in text:
        return "present"
    if e["id"] + "@" in text:
        raise EditError(f"{e['file']} holds another version of {e['id']}: rebuild from a clean tree")
    if check_only:
        return "missing"
    lines = text.split("\n")
    i = place(lines, e)
    mark = comment(e["file"], e["marker"])
    if e["op"] == "prefix":
        code = lines[i]
        indent = code[: len(code) - len(code.lstrip())]
        lines[i] = f"{indent}{e['lines'][0]} {code.lstrip()} {mark}"
    elif e["op"] == "replace":
        old, new = e["lines"]
        if old not in lines[i]:
            raise EditError(f"{e['where']}: `{old}` is not on the line found by `at {e['at']}`")
        lines[i] = f"{lines[i].replace(old, new, 1)} {mark}"
    else:
        indent = re.match(r"\s*", lines[i]).group(0)
        added = [f"{indent}{l} {mark}" if l.strip() else l for l in e["lines"]]
        at = i if e["op"] == "insert-before" else i + 1
        lines[at:at] = added
    tmp = path + ".artpilot-tmp"
    with open(tmp, "w", encoding="latin-1") as f:
        f.write("\n".join(lines))
    os.chmod(tmp, os.stat(path).st_mode)  # the wrapper stays executable
    os.replace(tmp, path)
    with open(path, encoding="latin-1") as f:
        if e["marker"] not in f.read():
            raise EditError(f"{e['file']}: {e['id']} did not apply")
    return "applied"


def main(argv):
    check_only = bool(argv) and argv[0] == "--check"
    args = argv[1:] if check_only else argv
    if len(args) < 3 or args[0] not in ("source", "prefix"):
        print(__doc__.split("\n\n")[1], file=sys.stderr)
        return 2
    kind, tree, files = args[0], args[1], args[2:]
    missing = 0
    try:
        for path in files:
            for e in parse(path):
                if e["tree"] != kind:
                    continue
                state = apply(tree, e, check_only)
                missing += state == "missing"
                print(f"{e['file']}: {e['id']} {state} ({e['marker'].rsplit('@', 1)[1]})")
    except (EditError, OSError) as err:
        print(f"error: {err}", file=sys.stderr)
        return 1
    return 1 if missing else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1:]))
