"""Errors of a run, ROS-free (the headless loop raises them without importing rclpy)."""


class GraphError(RuntimeError):
    """The graph failed in flight (a node died, the lockstep stalled): exit code 1."""


def error_lines(e):
    """The lines of a bad-input error for ``autoflight: error: ...``: one, or, for an error with
    several ``problems`` (a PlanError's (field, problem) pairs, a MissionError's lines), the
    file's name and count, then one problem per line."""
    from pathlib import Path
    problems = getattr(e, 'problems', None)
    if problems and len(problems) > 1:
        source = str(getattr(e, 'source', '') or '')
        lines = e.lines() if hasattr(e, 'lines') else [str(p) for p in problems]
        return [f'{Path(source).name or source}: {len(problems)} problems:'] + [f'  {x}' for x in lines]
    return [str(e)]
