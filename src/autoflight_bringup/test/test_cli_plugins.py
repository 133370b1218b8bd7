"""Subcommands of other packages (entry-point group ``autoflight.commands``): dispatched with
their arguments, and a one-line error naming the package when a known one is not installed."""
import pytest

from autoflight_bringup import cli


class _EP:
    def __init__(self, name, fn):
        self.name, self.value, self._fn = name, 'some_pkg.mod:main', fn

    def load(self):
        return self._fn


def test_plugin_gets_its_arguments(monkeypatch):
    seen = []
    ep = _EP('do-it', lambda argv: seen.append(argv) or 7)
    monkeypatch.setattr(cli, 'plugin_commands', lambda: {'do-it': ep})
    assert cli.main(['do-it', '--x', '1']) == 7
    assert seen == [['--x', '1']]
    assert 'do-it' in cli.build_parser().format_help()


def test_missing_known_plugin_names_its_package(monkeypatch, capsys):
    monkeypatch.setattr(cli, 'plugin_commands', lambda: {})
    assert cli.main(['design-inner-loop', '--aircraft', 'da42']) == 2
    err = capsys.readouterr().err.strip()
    assert err == ('autoflight: error: design-inner-loop is a command of the package '
                   'autoflight_design, which is not installed '
                   '(colcon build --packages-up-to autoflight_design)')


def test_plugin_does_not_replace_a_builtin_command(monkeypatch):
    ep = _EP('fly', lambda argv: 7)
    monkeypatch.setattr(cli, 'plugin_commands', lambda: {'fly': ep})
    with pytest.raises(SystemExit) as e:   # the built-in fly: its plan argument is missing
        cli.main(['fly'])
    assert e.value.code == 2
