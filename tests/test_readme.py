"""Every Python block of the README and of docs/*.md runs as written.

Each file's blocks run on their own, as a reader pasting that page into one
session would: in order, in one namespace per file, in a scratch folder.
Blocks whose docstring opens with a file name (`\"\"\"my_agent.py: ...`) are
modules: they are written to that file, on `sys.path`. Long trainings are
scaled down by the substitutions below, and only those.

The README is also checked as the entry point: short, with a table of
contents that links every doc, and every relative link in it and in the
docs leads to a file (and heading) that exists.
"""

import glob
import os
import re
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
README = os.path.join(ROOT, 'README.md')
DOCS = sorted(glob.glob(os.path.join(ROOT, 'docs', '*.md')))
FILES = [README] + DOCS
MAX_README_LINES = 260

# Training budgets the docs state for real use -> a few seconds here.
SCALE_DOWN = {'episodes=600': 'episodes=4', 'episodes=100': 'episodes=3'}

_MODULE = re.compile(r'"""(\w+\.py): ')

# What the blocks say they do, checked on the file whose (non-module) blocks
# contain the pattern, wherever those blocks live: (pattern, check).
PROMISES = (
    (r'^source_vector = ',
     lambda ns, tmp: ns['source_vector'].shape == (9,)),
    (r'^obs, reward, terminated, truncated, info = venv\.step',
     lambda ns, tmp: ns['obs'].shape[-1] in (13,)),
    (r"agent\.save\('ppo_reacher3\.pt'\)",
     lambda ns, tmp: (tmp / 'ppo_reacher3.pt').exists()),
)


def _rel(path):
  return os.path.relpath(path, ROOT)


def _read(path):
  with open(path) as f:
    return f.read()


def python_blocks(path):
  """The ```python blocks of one markdown file, in order."""
  return re.findall(r'```python\n(.*?)```', _read(path), re.S)


def markdown_modules(paths=None):
  """{file name: code} of the module blocks (their docstring opens with the
  file name, e.g. `\"\"\"my_agent.py: ...`) of the README and docs/*.md."""
  modules = {}
  for path in FILES if paths is None else paths:
    for block in python_blocks(path):
      match = _MODULE.match(block)
      if match:
        assert match.group(1) not in modules, f'{match.group(1)} twice'
        modules[match.group(1)] = block
  return modules


def _promises_of(path):
  code = [b for b in python_blocks(path) if not _MODULE.match(b)]
  return [(pattern, check) for pattern, check in PROMISES
          if any(re.search(pattern, b, re.M) for b in code)]


def test_docs_have_the_blocks_they_promise():
  blocks = [b for path in FILES for b in python_blocks(path)]
  modules = markdown_modules()
  assert {'my_agent.py', 'kickstart.py', 'kick_config.py'} <= set(modules)
  assert len(modules) >= 3 and len(blocks) - len(modules) >= 5
  # Every promise is checked on some file: none is silently dropped.
  for pattern, _ in PROMISES:
    assert any(pattern in dict(_promises_of(p)) for p in FILES), pattern


@pytest.mark.parametrize('path', FILES, ids=_rel)
def test_every_python_block_runs(path, tmp_path, monkeypatch):
  blocks = python_blocks(path)
  if any('gym_compat' in b for b in blocks):
    pytest.importorskip('shimmy')
  monkeypatch.chdir(tmp_path)
  monkeypatch.syspath_prepend(str(tmp_path))
  namespace = {'__name__': 'readme'}
  written = []
  try:
    for block in blocks:
      match = _MODULE.match(block)
      if match:
        (tmp_path / match.group(1)).write_text(block)
        written.append(match.group(1)[:-len('.py')])
        continue
      for long, short in SCALE_DOWN.items():
        block = block.replace(long, short)
      exec(compile(block, path, 'exec'), namespace)  # pylint: disable=exec-used
  finally:
    for name in written:
      sys.modules.pop(name, None)
  # The blocks did what they say.
  for pattern, check in _promises_of(path):
    assert check(namespace, tmp_path), f'{_rel(path)}: {pattern}'


# -- the README as the entry point ---------------------------------------------


def _prose(text):
  """The text without fenced code blocks and inline code (no links there)."""
  text = re.sub(r'^\s*```.*?^\s*```', '', text, flags=re.S | re.M)
  return re.sub(r'`[^`\n]*`', '', text)


def _links(path):
  return re.findall(r'\]\(([^)\s]+)\)', _prose(_read(path)))


def _anchor(heading):
  """GitHub's anchor of a heading: lower case, punctuation dropped, spaces
  to hyphens."""
  heading = heading.strip().lower().replace('`', '')
  return re.sub(r'[^\w\- ]', '', heading).replace(' ', '-')


def _anchors(path):
  return {_anchor(h) for h in re.findall(r'^#+ (.*)$', _prose(_read(path)),
                                         re.M)}


def test_readme_is_short():
  with open(README) as f:
    lines = len(f.readlines())
  assert lines <= MAX_README_LINES, f'README.md has {lines} lines'


def test_readme_contents_link_every_section_and_doc():
  text = _read(README)
  contents = re.search(r'^## Contents\n(.*?)^## ', text, re.S | re.M)
  assert contents, 'README.md has no "## Contents" section'
  links = set(re.findall(r'\]\(([^)\s]+)\)', contents.group(1)))
  for doc in DOCS:
    assert _rel(doc) in links, f'the contents do not link {_rel(doc)}'
  for heading in re.findall(r'^## (.*)$', _prose(text), re.M):
    if heading != 'Contents':
      assert '#' + _anchor(heading) in links, f'no link to "{heading}"'


@pytest.mark.parametrize('path', FILES, ids=_rel)
def test_relative_links_lead_somewhere(path):
  for link in _links(path):
    if re.match(r'[a-z]+:', link):  # https:, mailto:
      continue
    target, _, anchor = link.partition('#')
    target = (os.path.normpath(os.path.join(os.path.dirname(path), target))
              if target else path)
    assert os.path.exists(target), f'{_rel(path)}: {link}: no such file'
    if anchor and target.endswith('.md'):
      assert anchor in _anchors(target), f'{_rel(path)}: {link}: no heading'


@pytest.mark.parametrize('path', DOCS, ids=_rel)
def test_each_doc_opens_with_an_intro_and_a_link_back(path):
  head = _read(path).split('\n## ')[0]
  assert head.startswith('# ') and '](../README.md)' in head
