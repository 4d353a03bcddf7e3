"""The garment viewer: a local web page and JSON API for every capability, and a live loop.

``garment serve`` starts it on http://127.0.0.1:8000 (needs the ``viewer`` extra:
``pip install 'garment-perception[viewer]'``). :func:`create_app` builds the FastAPI
application for embedding or testing; :mod:`~garment_perception.viewer.tasks` runs one
capability on decoded arrays and is usable without FastAPI.
"""

from garment_perception.viewer.tasks import TASKS, TaskOutput, pick_task, run_task

__all__ = ["TASKS", "TaskOutput", "ViewerSettings", "create_app", "pick_task", "run_task"]


def __getattr__(name):
    # the web parts import FastAPI only when asked for
    if name in ("ViewerSettings", "create_app"):
        from garment_perception.viewer import app

        return getattr(app, name)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
