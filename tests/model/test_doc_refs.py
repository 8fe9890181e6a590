"""Every pointer from the code and the docs to a docs file leads somewhere (issue 19).

Scanned: the comments and docstrings of src/, bench/ and examples/ (every .py and .toml,
read as one text with the indentation and ``#`` of each line dropped, so that a reference
may run over a line break), README.md, bench/README.md, validation/README.md, docs/*.md.
Forms, as the sources write them:

- ``docs/NAME.md``: the file exists.
- ``docs/NAME.md §N``, ``§N.M``, ``§N-§M``, ``§N, §M``, ``§N/§M``, ``§N and §M``: each is a
  numbered heading of the file (``## N. ...``, ``### N.M ...``); ``§N item K``: section N
  has a numbered list item K.
- ``docs/NAME.md, step N`` (``steps N-M``, ``steps N and M``): the file has a numbered,
  bold-titled item ``N. **...**`` (docs/sources.md's steps of the source step).
- ``docs/NAME.md, "Title"`` (also ``docs/NAME.md "Title"``, ``("Title"``, after the § or
  step numbers, and ``"A" and "B"``): a heading of the file (``#`` to ``####``, outside code
  blocks) or a run-in title (``**Title.**`` or ``*Title:*`` opening a paragraph or a list
  item) is the title or starts with it (at a word boundary: ``"First run"`` names ``## First run:
  compiling the kernels``; Greek letters match the code's spelling, ``Φ`` as ``Phi``).
- A title given with a § or a step lies in that section (or a subsection) or step.
- ``path.py, "Title"`` (a section of a code docstring) is a failure: the explanations the
  code cites live in docs/.
- A bare ``§N`` in a .py or .toml file belongs to the docs file named last before it in the same
  source file.
- A markdown link ``[..](PATH#anchor)`` in README.md or docs/: PATH exists (relative to the
  linking file), the anchor is the GitHub slug of one of its headings.
- Any other ``*.md`` path (``numerics.md``, ``MODEL.md``, ``../shared/...``, an absolute
  path) is a failure unless it is a file of the repository named from its root
  (``README.md``, ``bench/README.md``): the code and the docs cite only the repository.
  ``report.md`` is a file the program writes, not a reference.

Not checked: a bare ``§N`` inside docs/ (it names the file's own section, another docs
file's named earlier in the sentence, or a paper's section, and cannot be told apart).
"""
import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
DOCS = ROOT / "docs"
WRITTEN = {"report.md"}          # files the program writes (validation, ensemble reports)

PATH = re.compile(r"(?<![\w/.~-])(?P<path>(?:\.\.?/|~/|/)?(?:[\w.{}$-]+/)*[\w-]+\.md)\b")
SEC = r"§(\d+(?:\.\d+)*)"
SECS = re.compile(rf"\s*(?:\(\s*)?{SEC}((?:\s*(?:-|–|/|,|and)\s*{SEC})*)")
MORE_SEC = re.compile(rf"\s*(?:-|–|/|,|and)\s*{SEC}")
ITEM = re.compile(r"\s+items?\s+(\d+)")
STEPS = re.compile(r"\s*,?\s*(?:and\s+)?steps?\s+(\d+)((?:\s*(?:-|–|,|and)\s*\d+)*)")
TITLE = re.compile(r'(?:,\s*|\s+|\s*\(\s*|\s*,?\s*and\s+)"([^"]+)"')
BARE_SEC = re.compile(SEC)
PY_TITLE = re.compile(r'(?<![\w/.])(?P<path>(?:\w+/)*\w+\.py),\s*"(?P<title>[^"]+)"')
LINK = re.compile(r"\]\((?P<target>[^)\s#]*)(?:#(?P<anchor>[^)\s]*))?\)")


# ---- the docs: headings, numbered sections, steps --------------------------------------

def doc_lines(path: Path) -> list:
    """The lines of a markdown file outside its fenced code blocks."""
    out, fence = [], False
    for line in path.read_text().splitlines():
        if line.lstrip().startswith("```"):
            fence = not fence
            continue
        if not fence:
            out.append(line)
    return out


GREEK = {"Φ": "Phi", "φ": "phi", "Ψ": "Psi", "ψ": "psi", "β": "beta", "η": "eta", "θ": "theta",
         "δ": "delta", "γ": "gamma", "ρ": "rho", "\u0304": ""}     # the code's spelling


def normal(s: str) -> str:
    """A title as the code may quote it: no backticks, one space, Greek spelled out."""
    for k, v in GREEK.items():
        s = s.replace(k, v)
    return " ".join(s.replace("`", "").split())


class Doc:
    """What a docs file offers a reference: headings, run-in titles (each with the numbered
    section and the step it lies in), section numbers and their numbered items, steps."""

    def __init__(self, path: Path):
        self.path = path
        self.headings, self.titles, self.sections, self.steps = [], [], {}, set()
        current = step = None
        for line in doc_lines(path):
            h = re.match(r"^(#{1,4})\s+(.*?)\s*#*\s*$", line)
            if h:
                text = normal(h.group(2))
                n = re.match(r"^§?(\d+(?:\.\d+)*)\.?(?=\s)", text)
                if n:
                    current = n.group(1)
                    self.sections[current] = set()
                elif len(h.group(1)) <= 2:
                    current = None
                step = None
                self.headings.append(text)
                self.titles.append((text, current, None))
                if n:                                   # "3.2 Closure (B)": "Closure (B)"
                    self.titles.append((text[n.end():].strip(), current, None))
                continue
            top = re.match(r"^(\d+)\.\s+\*\*", line)
            if top:
                step = int(top.group(1))
                self.steps.add(step)
            elif line.strip() and not line[0].isspace():
                step = None
            b = re.match(r"^\s*(?:\d+\.\s+|[-*]\s+)?(\*\*?)([^*]+?)\1(?!\*)", line)
            if b:
                self.titles.append((normal(b.group(2)).rstrip(".:"), current, step))
            k = re.match(r"^\s*(\d+)\.\s", line)
            if k and current is not None:
                self.sections[current].add(int(k.group(1)))

    def has_title(self, title: str, sections=(), steps=()) -> bool:
        """Whether a heading or run-in title is ``title`` or starts with it, within one of
        ``sections`` (or a subsection) and one of ``steps`` where they are given."""
        t = normal(title)
        for h, sec, step in self.titles:
            if not (h == t or (h.startswith(t) and not h[len(t)].isalnum())):
                continue
            if sections and not any(sec is not None and (sec == n or sec.startswith(n + "."))
                                    for n in sections):
                continue
            if steps and step not in steps:
                continue
            return True
        return False

    def anchors(self) -> set:
        """GitHub's anchors of the headings."""
        out = set()
        for h in self.headings:
            s = re.sub(r"[^\w\- ]", "", h.lower())
            out.add(s.replace(" ", "-"))
        return out


_DOCS = {}


def doc(path: Path):
    key = path.resolve()
    if key not in _DOCS:
        _DOCS[key] = Doc(path) if path.is_file() else None
    return _DOCS[key]


# ---- the references -------------------------------------------------------------------

def flat_py(text: str) -> str:
    """A .py file as one line: each line without its indentation and comment marks."""
    return " ".join(re.sub(r"^\s*#*\s?", "", line) for line in text.splitlines())


def flat_md(text: str) -> str:
    """A .md file as one line; in its code blocks without the comment marks."""
    out, fence = [], False
    for line in text.splitlines():
        if line.lstrip().startswith("```"):
            fence = not fence
        out.append(re.sub(r"^\s*#*\s?", "", line) if fence else line.strip())
    return " ".join(out)


def inside(path: Path) -> bool:
    try:
        path.resolve().relative_to(ROOT)
    except ValueError:
        return False
    return True


def check_text(text: str, where: str, bare_sections: bool) -> tuple:
    """(problems, number of references checked) of one flattened text."""
    problems, count = [], 0
    used = []                      # spans of the § that follow a named file
    bare = []                      # the other §: (position, number, the file named before)
    refs = list(PATH.finditer(text))
    for i, m in enumerate(refs):
        name = m.group("path")
        if Path(name).name in WRITTEN and not name.startswith(("/", "~", "..")):
            continue
        count += 1
        target = ROOT / name
        if name.startswith(("/", "~")) or not inside(target) or not target.is_file():
            problems.append(f"{where}: {name}: not a file of the repository "
                            "(write docs/NAME.md or a path from the repository root)")
            continue
        if not name.startswith("docs/"):
            continue
        d = doc(target)
        end = refs[i + 1].start() if i + 1 < len(refs) else len(text)
        tail, pos = text[m.end():end], 0
        secs, steps = [], []
        s = SECS.match(tail)
        if s:
            secs = [s.group(1)] + [x.group(1) for x in MORE_SEC.finditer(s.group(2))]
            used.append((m.end() + s.start(), m.end() + s.end()))
            pos = s.end()
            for n in secs:
                if n not in d.sections:
                    problems.append(f"{where}: {name} §{n}: no such section "
                                    f"(sections: {', '.join(sorted(d.sections))})")
            it = ITEM.match(tail, pos)
            if it:
                pos = it.end()
                k, sec = int(it.group(1)), secs[-1]
                if sec in d.sections and k not in d.sections[sec]:
                    problems.append(f"{where}: {name} §{sec} item {k}: no such item")
        while True:
            st = STEPS.match(tail, pos)
            if not st:
                break
            pos = st.end()
            nums = [int(st.group(1))] + [int(x) for x in re.findall(r"\d+", st.group(2))]
            if re.match(r"\s*[-–]", st.group(2)):
                nums = list(range(nums[0], nums[-1] + 1))
            steps += nums
            for k in nums:
                if k not in d.steps:
                    problems.append(f"{where}: {name} step {k}: no such step "
                                    f"(steps: {sorted(d.steps)})")
        while True:
            t = TITLE.match(tail, pos)
            if not t:
                break
            pos = t.end()
            if not d.has_title(t.group(1)):
                problems.append(f'{where}: {name}, "{normal(t.group(1))}": no such heading')
            elif not d.has_title(t.group(1), secs, steps):
                scope = ", ".join([f"§{n}" for n in secs] + [f"step {k}" for k in steps])
                problems.append(f'{where}: {name}, "{normal(t.group(1))}": not in {scope}')
        if bare_sections:
            for b in BARE_SEC.finditer(tail, pos):
                bare.append((m.end() + b.start(), b.group(1), name, d))
    for m in PY_TITLE.finditer(text):
        count += 1
        problems.append(f'{where}: {m.group("path")}, "{normal(m.group("title"))}": a section '
                        "of a code docstring; cite the docs section that explains it")
    if bare_sections:
        first = refs[0].start() if refs else len(text)
        for b in BARE_SEC.finditer(text[:first]):
            problems.append(f"{where}: §{b.group(1)} before any docs file is named")
        for at, n, name, d in bare:
            if any(a <= at < e for a, e in used):
                continue
            count += 1
            if n not in d.sections:
                problems.append(f"{where}: §{n} (of {name}, named before it): "
                                "no such section")
    return problems, count


def check_links(path: Path) -> tuple:
    """Markdown links of a .md file to files of the repository and their anchors."""
    problems, count = [], 0
    for m in LINK.finditer(path.read_text()):
        target, anchor = m.group("target"), m.group("anchor")
        if re.match(r"^[a-z]+:", target):
            continue
        count += 1
        dest = (path.parent / target) if target else path
        where = path.relative_to(ROOT).as_posix()
        if not inside(dest) or not dest.exists():
            problems.append(f"{where}: link ({target}): no such file in the repository")
            continue
        if anchor and dest.suffix == ".md" and anchor not in doc(dest).anchors():
            problems.append(f"{where}: link ({target}#{anchor}): no such heading")
    return problems, count


def sources() -> list:
    """(path, is_code): the code, case files and markdown files scanned."""
    py = [p for d in ("src", "bench", "examples") for ext in ("py", "toml")
          for p in sorted((ROOT / d).rglob(f"*.{ext}"))]
    md = [ROOT / "README.md", ROOT / "bench" / "README.md", ROOT / "validation" / "README.md"]
    return [(p, True) for p in py] + [(p, False) for p in md + sorted(DOCS.glob("*.md"))]


def check_repository() -> tuple:
    problems, count = [], 0
    for path, is_code in sources():
        text = path.read_text()
        where = path.relative_to(ROOT).as_posix()
        if is_code:
            p, c = check_text(flat_py(text), where, bare_sections=True)
        else:
            p, c = check_text(flat_md(text), where, bare_sections=False)
            lp, lc = check_links(path)
            p, c = p + lp, c + lc
        problems += p
        count += c
    return problems, count


# ---- the tests -------------------------------------------------------------------------

def test_every_docs_reference_resolves():
    problems, count = check_repository()
    assert count > 300, f"only {count} references found: the parser lost its forms"
    assert not problems, f"{len(problems)} broken references:\n" + "\n".join(problems)


FAKE_DOCS = {
    "model.md": """# The model

## 2. Mass

## 3. Dilatancy and friction

### 3.1 Closure (A)

### 3.2 Closure (B) [P]

## 4. Excess pore pressure

## 8. Energy

## 10. Departures

1. **Clip** [E].
2. **Static law** [E].
3. **Skeleton energy** [E].

## 11. Unsaturated columns

### 11.3 Pressures

### 11.4 Momentum
""",
    "performance.md": """# Performance

## Rules of speed

```
## Last run (a comment in a code block, not a heading)
```

## First run: compiling the kernels
""",
    "sources.md": """# Source step

## Method, in the order of the code

1. **Closure.** Text.
2. **Stick/slip decision.** Text.
3. **Dilatancy.** Text.
4. **Stage A.** Text.

   **Φ-forces beside a film.** Text.
5. **Stage B.** Text, with its
   *Stages A and B to their fixed point:* text.
6. **Pore flux.** Text.
7. **Clean-up.** Text.

**Coupled passes.** Text.
""",
    "case-format.md": "# Case file format\n",
}


@pytest.fixture
def fake_repo(tmp_path, monkeypatch):
    """A repository with the docs files of FAKE_DOCS only."""
    monkeypatch.setattr(sys.modules[__name__], "ROOT", tmp_path)
    (tmp_path / "docs").mkdir()
    for name, text in FAKE_DOCS.items():
        (tmp_path / "docs" / name).write_text(text)
    return tmp_path


@pytest.mark.parametrize("text, found", [
    ("see docs/model.md §4.", None),
    ("see docs/model.md §3.1 and §11.4.", None),
    ("see docs/model.md §11.3-§11.4.", None),
    ("see docs/model.md §10 item 3.", None),
    ("see docs/model.md §10 item 99.", "item 99"),
    ("see docs/model.md §14.", "§14"),
    ("see docs/model.md §4, §14.", "§14"),
    ("see docs/model.md §2-§15.", "§15"),
    ("see docs/model.md §8; unsaturated\n    # columns §11.9.", "§11.9"),
    ("see docs/nomodel.md.", "nomodel.md"),
    ("see model.md §4.", "model.md"),
    ("see MODEL.md.", "MODEL.md"),
    ("see ../shared/ENERGY.md.", "../shared/ENERGY.md"),
    ("see /work/shared/MODEL.md.", "/work/shared/MODEL.md"),
    ('see docs/performance.md, "First run".', None),
    ('see docs/performance.md, "First\n    run".', None),
    ('see docs/performance.md, "First runs".', "First runs"),
    ('see docs/performance.md, "Rules of speed" and "Last run".', "Last run"),
    ('see docs/performance.md, "Rules of speed", "First run".', None),
    ('see docs/sources.md, step 5, "Stages A and B to their fixed point".', None),
    ('see docs/sources.md, steps 6-7.', None),
    ('see docs/sources.md, step 3, and step 9.', "step 9"),
    ('see docs/sources.md "Uncoupled passes".', "Uncoupled passes"),
    ('help="case file (docs/case-format.md")', None),
    ("writes DIR/report.md", None),
    ('see docs/sources.md, step 2, "Coupled passes".', "not in step 2"),
    ('see docs/sources.md, step 4, "Phi-forces beside a film".', None),
    ('see docs/sources.md, step 4, "Φ-forces beside a film".', None),
    ('see docs/sources.md, step 6, "Phi-forces beside a film".', "not in step 6"),
    ('see docs/model.md §3, "Closure (B)".', None),
    ('see docs/model.md §4, "Closure (B)".', "not in §4"),
    ('see docs/model.md §3.2 "Closure (B)".', None),
    ('see numerics/__init__.py, "Rules of compile time".', "code docstring"),
])
def test_checker_finds_broken_references(fake_repo, text, found):
    """The checker of the test above passes good references and names broken ones."""
    problems, count = check_text(flat_py(text), "text", bare_sections=True)
    assert count >= 1 or "report.md" in text
    if found is None:
        assert not problems, problems
    else:
        assert len(problems) == 1 and found in problems[0], problems


def test_checker_finds_broken_links(fake_repo):
    tmp_path = fake_repo
    (tmp_path / "docs" / "a.md").write_text("# A\n\n## The part\n\n```\n## Not a heading\n```\n")
    b = tmp_path / "b.md"
    b.write_text("[a](docs/a.md) [p](docs/a.md#the-part) [n](docs/a.md#not-a-heading) "
                 "[c](docs/c.md) [w](https://example.org/x.md)")
    problems, count = check_links(b)
    assert count == 4
    assert [p.split(": ", 1)[1] for p in problems] == [
        "link (docs/a.md#not-a-heading): no such heading",
        "link (docs/c.md): no such file in the repository"]
