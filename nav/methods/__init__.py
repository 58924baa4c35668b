"""Steering methods, selectable by name: the paper's `paper` and its ablations `vfh-nn` and
`vfh`; the baselines `vfh+`, `vfh*` and `dwa`; `paper*` (the paper's method along a grid path).

Adding a method is one file: put a module in this package that defines a `Method` subclass with
a unique `name` and lists it in a module-level tuple `METHODS`. `available_methods()` finds it.
"""

from nav.methods.base import (
    Method,
    MethodContext,
    SteeringDecision,
    UnknownMethodError,
    available_methods,
    create_method,
    method_class,
)

__all__ = ["Method", "MethodContext", "SteeringDecision", "UnknownMethodError",
           "available_methods", "create_method", "method_class"]
