#!/usr/bin/env python3
"""Lists the longest functions and files of the C++ sources (a rough brace-matching parse:
comments and strings are skipped, a block whose header has a parameter list at namespace or class
scope counts as a function; lambdas and nested blocks count towards their function).

  scripts/function-lengths.py [-n 10] [DIR ...]     (default: src render include bench)
"""
import argparse
import os
import re
import sys

CONTROL = re.compile(r'^\s*(if|for|while|switch|catch|do|else|try|return)\b')


def strip(text):
    """Blanks comments, string and character literals, keeping newlines (line numbers hold)."""
    out, i, n = [], 0, len(text)
    while i < n:
        c = text[i]
        if text.startswith('//', i):
            j = text.find('\n', i)
            i = n if j < 0 else j
        elif text.startswith('/*', i):
            j = text.find('*/', i + 2)
            j = n if j < 0 else j + 2
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif text.startswith('R"', i):
            m = re.match(r'R"([^(]*)\(', text[i:])
            end = ')' + m.group(1) + '"'
            j = text.find(end, i)
            j = n if j < 0 else j + len(end)
            out.append(re.sub(r'[^\n]', ' ', text[i:j]))
            i = j
        elif c in '"\'':
            j = i + 1
            while j < n and text[j] != c:
                j += 2 if text[j] == '\\' else 1
            out.append(' ' * (j + 1 - i))
            i = j + 1
        else:
            out.append(c)
            i += 1
    return ''.join(out)


def functions(path):
    text = open(path, encoding='utf-8', errors='replace').read()
    text = strip(re.sub(r'(?m)^[ \t]*#.*$', '', text))  # preprocessor lines are no headers
    stack, found, header_start, header = [], [], 0, ''
    line = 1
    for ch in text:
        if ch == '\n':
            line += 1
        if ch == '{':
            kind = 'block'
            h = header.strip()
            enclosing = stack[-1][0] if stack else 'namespace'
            if re.search(r'\bnamespace\b', h) or h.startswith('extern "C"'):
                kind = 'namespace'
            elif re.search(r'\b(class|struct|union|enum)\b[^()]*$', h):
                kind = 'type'
            elif '(' in h and enclosing in ('namespace', 'type') and not CONTROL.match(h) and not h.endswith('='):
                kind = 'function'
            stack.append((kind, header_start, h))
            header, header_start = '', line
        elif ch == '}':
            if stack:
                kind, start, h = stack.pop()
                if kind == 'function':
                    h = re.sub(r'__attribute__\s*\(\(.*?\)\)|\[\[.*?\]\]', '', h)
                    name = re.sub(r'\s+', ' ', h.split('(')[0]).strip().split(' ')[-1]
                    found.append((line - start + 1, name, path, start))
            header, header_start = '', line
        elif ch == ';':
            header, header_start = '', line
        else:
            if not header.strip() and not ch.isspace():
                header_start = line
            header += ch
    return found


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument('-n', type=int, default=10)
    ap.add_argument('dirs', nargs='*', default=['src', 'render', 'include', 'bench'])
    a = ap.parse_args()
    files, funcs = [], []
    for d in a.dirs:
        for root, _, names in os.walk(d):
            for f in names:
                if f.endswith(('.cpp', '.hpp', '.h')):
                    p = os.path.join(root, f)
                    files.append((sum(1 for _ in open(p, encoding='utf-8', errors='replace')), p))
                    funcs += functions(p)
    print('longest functions (lines, name, file:line):')
    for n, name, p, start in sorted(funcs, reverse=True)[:a.n]:
        print(f'  {n:5d}  {name}  {p}:{start}')
    print('longest files (lines):')
    for n, p in sorted(files, reverse=True)[:a.n]:
        print(f'  {n:5d}  {p}')


if __name__ == '__main__':
    sys.exit(main())
