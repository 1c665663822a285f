"""Static guards: no code-execution paths on input, no global-state randomness."""

import ast
import re
from pathlib import Path

SRC = Path(__file__).resolve().parents[1] / "src" / "robomech"

FORBIDDEN = re.compile(r"yaml\.load\(|yaml\.unsafe_load|yaml\.full_load|\bpickle\b|\bmarshal\b|\bshelve\b|"
                       r"(?<![\w.])eval\(|(?<![\w.])exec\(|shell\s*=\s*True")
LEGACY_RNG = {"rand", "randn", "randint", "random", "seed", "normal", "uniform", "choice", "shuffle", "permutation"}


def _sources():
    files = sorted(SRC.rglob("*.py"))
    assert len(files) > 10
    return files


def test_no_code_execution_paths():
    hits = []
    for f in _sources():
        for i, line in enumerate(f.read_text().splitlines(), 1):
            code = line.split("#", 1)[0]
            if FORBIDDEN.search(code):
                hits.append(f"{f.relative_to(SRC)}:{i}: {line.strip()}")
    assert not hits, "forbidden constructs:\n" + "\n".join(hits)


def test_no_global_numpy_random():
    hits = []
    for f in _sources():
        tree = ast.parse(f.read_text())
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr in LEGACY_RNG:
                v = node.value
                if isinstance(v, ast.Attribute) and v.attr == "random" and isinstance(v.value, ast.Name) and v.value.id in ("np", "numpy"):
                    hits.append(f"{f.relative_to(SRC)}:{node.lineno}: np.random.{node.attr}")
            if isinstance(node, ast.Call) and isinstance(node.func, ast.Attribute) and node.func.attr == "default_rng" and not node.args and not node.keywords:
                hits.append(f"{f.relative_to(SRC)}:{node.lineno}: default_rng() without a seed")
    assert not hits, "\n".join(hits)


def test_guard_can_fail(tmp_path):
    assert FORBIDDEN.search("data = yaml.load(text)")
    assert FORBIDDEN.search("x = eval(s)")
    assert not FORBIDDEN.search("model.eval_pose(x)")
