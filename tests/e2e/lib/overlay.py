#!/usr/bin/env python3
"""A configuration file with some keys set, its comments and layout kept.

  overlay.py IN OUT KEY=VALUE...   OUT is IN with each KEY (a dotted path, e.g. run.autostart)
                                   given VALUE (YAML text), replaced on the key's own line
  overlay.py --line IN KEY         prints the line number of KEY in IN

A key that IN does not have is an error naming it (exit 2), so that a test never runs on a
file its edit silently missed. VALUE replaces the key's value, the whole of a flow list that
runs over several lines, or the block of keys under it; an empty VALUE deletes the key's line.
Only block mappings are walked (the shape of config/*.yaml), which is all the tests edit.
"""
import os
import re
import sys

KEY_LINE = re.compile(r"^(?P<indent> *)(?P<key>[A-Za-z_][A-Za-z0-9_]*):(?P<rest>.*)$")


def split_comment(rest):
    """The value text and what follows it (spaces and a comment), outside quotes."""
    quote = None
    for i, ch in enumerate(rest):
        if quote:
            quote = None if ch == quote else quote
        elif ch in "\"'":
            quote = ch
        elif ch == "#" and (i == 0 or rest[i - 1] == " "):
            value = rest[:i].rstrip()
            return value, rest[len(value):]
    return rest.rstrip(), ""


def index_keys(lines):
    """{dotted path: line index} of every key of the block mappings."""
    found, stack = {}, []
    for i, line in enumerate(lines):
        m = KEY_LINE.match(line)
        if not m:
            continue
        indent = len(m["indent"])
        while stack and stack[-1][0] >= indent:
            stack.pop()
        stack.append((indent, m["key"]))
        found.setdefault(".".join(k for _, k in stack), i)
    return found


def extent(lines, i):
    """How many lines the key at i spans: its flow list's continuation, or its block."""
    m = KEY_LINE.match(lines[i])
    value, _ = split_comment(m["rest"])
    end = i + 1
    depth = value.count("[") - value.count("]") + value.count("{") - value.count("}")
    while depth > 0 and end < len(lines):
        text, _ = split_comment(lines[end])
        depth += text.count("[") - text.count("]") + text.count("{") - text.count("}")
        end += 1
    if value.strip() == "":
        indent = len(m["indent"])
        while end < len(lines):
            line = lines[end]
            if line.strip() and len(line) - len(line.lstrip(" ")) <= indent:
                break
            end += 1
        while end > i + 1 and not lines[end - 1].strip():
            end -= 1
    return end - i


def set_key(lines, found, key, value):
    i = found[key]
    m = KEY_LINE.match(lines[i])
    _, tail = split_comment(m["rest"])
    span = extent(lines, i)
    if value == "":
        lines[i:i + span] = [None] * span
        return
    new = " " + value
    comment = tail.lstrip(" ")
    if comment:
        # The comment stays in its column where the new value fits before it.
        column = len(m["rest"]) - len(comment)
        new = new.ljust(column - 1) + " " + comment
    lines[i:i + span] = [f"{m['indent']}{m['key']}:{new}"] + [None] * (span - 1)


def main(argv):
    if len(argv) == 3 and argv[0] == "--line":
        found = index_keys(open(argv[1]).read().split("\n"))
        if argv[2] not in found:
            sys.exit(f"overlay: {argv[1]} has no key {argv[2]}")
        print(found[argv[2]] + 1)
        return
    if len(argv) < 2:
        sys.exit(__doc__)
    source, target, pairs = argv[0], argv[1], argv[2:]
    lines = open(source).read().split("\n")
    found = index_keys(lines)
    for pair in pairs:
        key, eq, value = pair.partition("=")
        if not eq:
            sys.exit(f"overlay: '{pair}' is not KEY=VALUE")
        if key not in found:
            print(f"overlay: {source} has no key {key}", file=sys.stderr)
            sys.exit(2)
        set_key(lines, found, key, value)
    # Written aside and renamed over the target, as an editor saves (a daemon that watches the
    # file never reads half of it), with the mode and owner of the file it replaces.
    aside = target + ".overlay"
    with open(aside, "w") as out:
        out.write("\n".join(line for line in lines if line is not None))
    if os.path.exists(target):
        st = os.stat(target)
        os.chmod(aside, st.st_mode & 0o7777)
        if os.geteuid() == 0:
            os.chown(aside, st.st_uid, st.st_gid)
    os.replace(aside, target)


if __name__ == "__main__":
    main(sys.argv[1:])
