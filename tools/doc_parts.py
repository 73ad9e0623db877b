"""The generated parts of a documentation page: the text between `<!-- generated: NAME -->` and
`<!-- end generated -->`, which tools/docs_reference.py and tools/doc_numbers.py rewrite."""
END = "<!-- end generated -->"


def _span(text, name, path):
    begin = f"<!-- generated: {name} -->"
    i = text.find(begin)
    j = text.find(END, i)
    if i < 0 or j < 0:
        raise SystemExit(f"{path}: no '{begin}' ... '{END}' part")
    return i + len(begin), j


def body(text, name, path):
    """The part's current text, without its surrounding newlines."""
    i, j = _span(text, name, path)
    return text[i:j].strip("\n")


def replace(text, name, new, path):
    """The page with the part's text replaced by `new`."""
    i, j = _span(text, name, path)
    return text[:i] + "\n" + new.rstrip("\n") + "\n" + text[j:]
