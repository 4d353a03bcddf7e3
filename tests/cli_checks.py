"""Checks shared by the command-line tests."""


def one_line_error(result):
    """Assert a CLI run failed with exit code 1 and one ``error:`` line; return the line."""
    assert result.exit_code == 1, result.output
    lines = result.output.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("error:")
    assert "Traceback" not in result.output
    return lines[0]
