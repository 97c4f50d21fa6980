"""A long list of models of one class, pickled as rows of values (a scenario's schedule).

Every plan goes to the writer process pickled (urvel.recorders.process), and pickling each Event model
of a long schedule costs ~6 µs (its state dict and fields set, built by Python code); a row of plain
values costs a fraction of that. The rows keep what pydantic's own pickle protocol keeps
(BaseModel.__getstate__ / __setstate__), so an unpickled model is the model that was pickled: its
values, its fields set, nothing validated again. Only for models without extra or private attributes.
"""

from __future__ import annotations

from operator import itemgetter
from typing import Any, TypeVar

from pydantic import BaseModel

from urvel.scenario.bulk import gc_paused

M = TypeVar("M", bound=BaseModel)
Rows = tuple[list[tuple], list[set[str]]]


def as_rows(models: list[M], cls: type[M]) -> Rows:
    """Each model's field values (in field order) and the fields it was given."""
    values = itemgetter(*cls.model_fields)
    return [values(m.__dict__) for m in models], [m.__pydantic_fields_set__ for m in models]


def from_rows(rows: Rows, cls: type[M]) -> list[M]:
    """The models again, each restored from the state pydantic's own pickling would have kept."""
    names = tuple(cls.model_fields)
    new, restore = cls.__new__, cls.__setstate__
    out = []
    with gc_paused():  # urvel.scenario.bulk
        for row, given in zip(*rows, strict=True):
            model = new(cls)
            restore(model, _state(dict(zip(names, row, strict=True)), given))
            out.append(model)
    return out


def _state(values: dict[str, Any], given: set[str]) -> dict[str, Any]:
    return {
        "__dict__": values,
        "__pydantic_extra__": None,
        "__pydantic_fields_set__": given,
        "__pydantic_private__": None,
    }
