"""docs/check_readme.py: which README lines it runs, and that a failing one fails it with its stderr."""
from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
_spec = importlib.util.spec_from_file_location("check_readme", ROOT / "docs" / "check_readme.py")
check_readme = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(check_readme)

README = """# x
```sh
not checked
```
<!-- check -->

```sh
echo one   # a comment
# skipped
true
```
```
also not checked
```
"""


def test_only_marked_sh_blocks_are_quick_commands():
    assert check_readme.quick_commands(README) == [(8, "echo one   # a comment"), (10, "true")]
    with pytest.raises(ValueError, match="must be ```sh"):
        check_readme.quick_commands("<!-- check -->\n```toml\na = 1\n```\n")
    with pytest.raises(ValueError, match="must be followed by"):
        check_readme.quick_commands("<!-- check -->\nprose\n```sh\ntrue\n```\n")


def test_a_failing_command_fails_with_its_stderr(tmp_path, capsys):
    f = tmp_path / "README.md"
    f.write_text("<!-- check -->\n```sh\ntrue\necho boom >&2; false\necho never\n```\n")
    assert check_readme.main(["--readme", str(f)]) == 1
    out, err = capsys.readouterr()
    assert "ok" in out and "never" not in out
    assert "README line 4: `echo boom >&2; false` exited 1" in err and "boom" in err
    f.write_text("<!-- check -->\n```sh\ntrue | head -1\n```\n")
    assert check_readme.main(["--readme", str(f)]) == 0


def test_the_readme_has_quick_commands():
    assert check_readme.quick_commands((ROOT / "README.md").read_text())
