#!/usr/bin/env python3
"""The functions of src/ and include/ longer than 80 lines, and their reasons.

docs/style.md's rule: no function over 80 lines without a reason written
beside it. The reason is a comment in the comment block directly above the
function (above its template line, if any) that starts with
"Long function:", e.g.

    // Long function: a table of the 18 trajectory columns.
    const std::vector<Column>& trajectory_columns() {

A function's length is counted from the line of its name to the line of its
closing brace, both included.

usage: long-functions.py [--check] [--limit N] [--pending FILE] [SOURCE_DIR]
  (no option)  list every function over the limit, longest first, with its
               reason or "NO REASON"
  --check      the same, and exit 1 if a function over the limit has no
               reason or a function within it still carries one (a stale
               reason); the test LongFunctions.EachHasItsReason runs this
  --pending F  functions whose reason is, for now, a row of F instead of a
               comment beside them: "path<TAB>function<TAB>reason" (# starts
               a comment). A row that names no unmarked function over the
               limit is stale and fails --check too, so the list only
               shrinks: move the reason beside the function, or split it

The scanner is a brace scanner, not a compiler: it blanks comments, string
and character literals (raw strings too) and preprocessor lines, then walks
the braces. At namespace or class scope a brace group is a function body
when the text before it (since the last ';', '{' or '}' at that scope) has a
parameter list and ends with ')', a trailing return type or a qualifier
(const, noexcept, override, final, mutable); braces of a constructor's
initialiser list and braces inside the parameter list (a default argument
"= {}") are part of that text. Namespace, class, struct and union
bodies are entered; other brace groups at that scope (initialisers, enums)
are skipped. Lambdas and local classes belong to the function that holds
them.
"""
import argparse
import pathlib
import re
import sys

LIMIT = 80
MARK = re.compile(r"Long function:\s*\S")
EXTENSIONS = (".cpp", ".hpp", ".h", ".cc")
QUALIFIERS = {"const", "noexcept", "override", "final", "mutable", "try"}
SCOPES = re.compile(r"^\s*(?:template\s*<.*>\s*)?(namespace|class|struct|union)\b(?!.*\()", re.S)
EXTERN_C = re.compile(r'^\s*extern\s*"[^"]*"\s*$')  # the "C" blanked
NAME = re.compile(r"((?:[A-Za-z_]\w*\s*(?:<[^<>()]*>)?\s*::\s*)*"
                  r"(?:operator\s*(?:\(\s*\)|[^\s(]+)|~?[A-Za-z_]\w*))\s*\(")


def blank(text):
    """text with comments, literals and preprocessor lines replaced by spaces
    (newlines kept, so that offsets keep their line numbers)."""
    out = list(text)
    i, n = 0, len(text)
    line_start = True

    def wipe(a, b):
        for k in range(a, b):
            if out[k] != "\n":
                out[k] = " "

    while i < n:
        ch = text[i]
        if line_start and ch == "#":
            j = i
            while j < n and text[j] != "\n":
                if text[j] == "\\" and j + 1 < n and text[j + 1] == "\n":
                    j += 2
                    continue
                j += 1
            wipe(i, j)
            i = j
            continue
        if ch == "\n":
            line_start = True
            i += 1
            continue
        if not ch.isspace():
            line_start = False
        if text.startswith("//", i):
            j = text.find("\n", i)
            j = n if j < 0 else j
            wipe(i, j)
            i = j
        elif text.startswith("/*", i):
            j = text.find("*/", i + 2)
            j = n if j < 0 else j + 2
            wipe(i, j)
            i = j
        elif ch == "R" and i + 1 < n and text[i + 1] == '"' and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_")) \
                or (ch in "uUL8" and re.match(r'(?:u8|u|U|L)R"', text[i:i + 4])
                    and (i == 0 or not (text[i - 1].isalnum() or text[i - 1] == "_"))):
            q = text.find('"', i)
            p = text.find("(", q)
            delim = text[q + 1:p]
            j = text.find(")" + delim + '"', p)
            j = n if j < 0 else j + len(delim) + 2
            wipe(i, j)
            i = j
        elif ch == '"' or (ch == "'" and not (i > 0 and text[i - 1].isalnum())):
            # A ' after a digit or letter is a digit separator (1'000).
            j = i + 1
            while j < n and text[j] != ch:
                j += 2 if text[j] == "\\" else 1
            wipe(i + 1, j)
            i = j + 1
        else:
            i += 1
    return "".join(out)


def line_of(text, pos):
    return text.count("\n", 0, pos) + 1


def matching(code, pos):
    """The offset of the brace that closes the one at pos."""
    depth = 0
    for k in range(pos, len(code)):
        if code[k] == "{":
            depth += 1
        elif code[k] == "}":
            depth -= 1
            if depth == 0:
                return k
    return len(code) - 1


def top_level(header):
    """header with everything inside (), [] and <> of templates removed."""
    out, depth = [], 0
    for ch in header:
        if ch in "([":
            depth += 1
            out.append(ch)
        elif ch in ")]":
            depth -= 1
            out.append(ch)
        elif depth == 0:
            out.append(ch)
    return "".join(out)


def is_function(header):
    h = header.strip()
    if "(" not in h or h.startswith(("=", ",")):
        return None
    flat = top_level(h)
    # An initialiser (x = {...}) but not operator=.
    if re.search(r"(?<![=!<>])=(?!=)", re.sub(r"operator\s*\S+", "", flat.split("(")[0])):
        return None
    last = re.findall(r"[A-Za-z_]\w*|\S", h)
    if not last:
        return None
    tail = last[-1]
    if not (tail == ")" or tail in QUALIFIERS or "->" in flat or tail == "]"):
        return None
    return NAME.search(header)


def scan(code, start, end, functions, base):
    """Record the functions whose bodies lie in code[start:end] at scope level."""
    header_start = start
    paren = 0  # depth of () in the current header
    i = start
    while i < end:
        ch = code[i]
        if ch in ";}" and paren == 0:
            header_start = i + 1
            i += 1
            continue
        if ch in "()":
            paren += 1 if ch == "(" else -1
            i += 1
            continue
        if ch != "{":
            i += 1
            continue
        if paren > 0:
            # A braced default argument or initialiser inside the parameter
            # list (f(Window w = {})): part of the header.
            i = matching(code, i) + 1
            continue
        header = code[header_start:i]
        close = matching(code, i)
        stripped = header.strip()
        if SCOPES.match(stripped) or EXTERN_C.match(stripped):
            scan(code, i + 1, close, functions, base)
            header_start = close + 1
            i = close + 1
            continue
        m = is_function(header)
        if m is None and re.search(r"\)\s*:", top_level(header)) and re.search(r"[\w>]\s*$", header):
            # A brace of a constructor's initialiser list: part of the header.
            i = close + 1
            continue
        if m is not None:
            name = re.sub(r"\s+", "", m.group(1))
            name_pos = header_start + m.start(1)
            functions.append((name, line_of(code, name_pos), line_of(code, close)))
        header_start = close + 1
        i = close + 1


def functions_of(path):
    text = path.read_text(errors="replace")
    code = blank(text)
    found = []
    scan(code, 0, len(code), found, 0)
    return text.splitlines(), found


def reason(lines, name_line):
    """The "Long function:" reason in the comment block above name_line."""
    k = name_line - 2  # the line above, 0-based
    # The rest of the declaration above the name line (return type, template).
    while k >= 0 and lines[k].strip() and not lines[k].lstrip().startswith(("//", "/*", "*")) \
            and not lines[k].rstrip().endswith((";", "}", "{")) and name_line - 2 - k < 4:
        k -= 1
    while k >= 0 and lines[k].lstrip().startswith(("//", "/*", "*")):
        m = MARK.search(lines[k])
        if m:
            return lines[k].split("Long function:", 1)[1].strip()
        k -= 1
    return None


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n", 1)[0])
    ap.add_argument("source", nargs="?", default=str(pathlib.Path(__file__).resolve().parent.parent))
    ap.add_argument("--check", action="store_true")
    ap.add_argument("--limit", type=int, default=LIMIT)
    ap.add_argument("--pending")
    args = ap.parse_args()
    root = pathlib.Path(args.source)
    pending = {}
    if args.pending:
        for n, line in enumerate(pathlib.Path(args.pending).read_text().splitlines(), 1):
            if not line.strip() or line.lstrip().startswith("#"):
                continue
            cells = line.split("\t")
            if len(cells) != 3 or not cells[2].strip():
                print(f"{args.pending}:{n}: expected path<TAB>function<TAB>reason", file=sys.stderr)
                return 2
            pending[(cells[0].strip(), cells[1].strip())] = cells[2].strip()
    used = set()
    rows, stale = [], []
    for sub in ("src", "include"):
        for path in sorted((root / sub).rglob("*")):
            if path.suffix not in EXTENSIONS or not path.is_file():
                continue
            lines, found = functions_of(path)
            for name, first, last in found:
                length = last - first + 1
                why = reason(lines, first)
                rel = path.relative_to(root)
                if length > args.limit and why is None and (str(rel), name) in pending:
                    used.add((str(rel), name))
                    why = "(pending) " + pending[(str(rel), name)]
                if length > args.limit:
                    rows.append((length, f"{rel}:{first}", name, why))
                elif why is not None:
                    stale.append((length, f"{rel}:{first}", name))
    rows.sort(key=lambda r: (-r[0], r[1]))
    missing = [r for r in rows if r[3] is None]
    for length, where, name, why in rows:
        print(f"{length:5d}  {where}  {name}  {why if why else 'NO REASON'}")
    for length, where, name in stale:
        print(f"{length:5d}  {where}  {name}  STALE: within {args.limit} lines but marked long")
    for path, name in sorted(set(pending) - used):
        stale.append((0, path, name))
        print(f"    -  {path}  {name}  STALE: a pending row, but no unmarked function over "
              f"{args.limit} lines of that name")
    print(f"{len(rows)} functions over {args.limit} lines, {len(missing)} without a reason, "
          f"{len(stale)} stale reasons")
    if args.check and (missing or stale):
        print(f"long-functions.py: each function over {args.limit} lines needs a "
              "'// Long function: <reason>' comment directly above it, or to be split "
              "into named steps (docs/style.md)", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
