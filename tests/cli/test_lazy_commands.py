"""The command table is lazy: `verify` imports only its own command module; every command is
still listed and found, also one whose module the table does not name."""

from __future__ import annotations

import json
import subprocess
import sys

from click.testing import CliRunner

from ssmcheck.cli import _COMMAND_MODULES, main


def _run(code: str) -> str:
    return subprocess.run([sys.executable, "-c", code], check=True, capture_output=True, text=True).stdout


def test_looking_up_verify_imports_no_other_command_module():
    out = _run(
        "import json, sys; from ssmcheck.cli import main; main.commands['verify']; "
        "print(json.dumps(sorted(m for m in sys.modules if m.startswith('ssmcheck.cli.'))))"
    )
    loaded = json.loads(out)
    assert "ssmcheck.cli.verify" in loaded
    others = {f"ssmcheck.cli.{m}" for m in _COMMAND_MODULES.values()} - {"ssmcheck.cli.verify"}
    assert others and not others & set(loaded)


def test_a_command_missing_from_the_table_is_still_found():
    out = _run(
        "from ssmcheck.cli import _COMMAND_MODULES, main\n"
        "del _COMMAND_MODULES['view']\n"
        "print('view' in main.commands, main.commands['view'].name)"
    )
    assert out.split() == ["True", "view"]


def test_every_command_listed_and_unknown_names_refused():
    assert set(_COMMAND_MODULES) <= set(main.commands)
    res = CliRunner().invoke(main, ["--help"])
    assert res.exit_code == 0 and all(name in res.output for name in _COMMAND_MODULES)
    res = CliRunner().invoke(main, ["no-such-command"])
    assert res.exit_code == 2 and "No such command" in res.output
