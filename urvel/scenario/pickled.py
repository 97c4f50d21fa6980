"""A long list of models of one class, pickled as rows of values (a scenario's schedule).

Every plan goes to the writer process pickled (urvel.recorders.process), and pickling each Event model
of a long schedule costs ~6 µs (its state dict and fields set, built by Python code); a row of plain
values costs a fraction of that. The rows keep
what pydantic's own pickle protocol keeps (BaseModel.__getstate__ / __setstate__), so an unpickled
model is the model that was pickled: its values, its fields set, nothing validated again. The models are restored as pydantic's __setstate__ does, its four attributes set directly: a
call of it per model cost twice as much. Only for models without extra or private attributes.
"""

from __future__ import annotations

from operator import itemgetter
from typing import TypeVar

from pydantic import BaseModel

from urvel.scenario.bulk import gc_paused

M = TypeVar("M", bound=BaseModel)
Rows = tuple[list[tuple], list[set[str]]]  # each model's values, and the fields it was given
_set = object.__setattr__  # as pydantic's own __setstate__ sets them (its _object_setattr)


def as_rows(models: list[M], cls: type[M]) -> Rows:
    """Each model's field values (in field order) and the fields it was given."""
    values = itemgetter(*cls.model_fields)
    return [values(m.__dict__) for m in models], [m.__pydantic_fields_set__ for m in models]


def from_rows(rows: Rows, cls: type[M]) -> list[M]:
    """The models again, each restored from the state pydantic's own pickling would have kept."""
    values, given = rows
    names = tuple(cls.model_fields)
    new = cls.__new__
    out = []
    with gc_paused():  # urvel.scenario.bulk
        for row, fields_set in zip(values, given, strict=True):
            model = new(cls)
            _set(model, "__dict__", dict(zip(names, row, strict=True)))
            _set(model, "__pydantic_fields_set__", fields_set)
            _set(model, "__pydantic_extra__", None)
            _set(model, "__pydantic_private__", None)
            out.append(model)
    return out
