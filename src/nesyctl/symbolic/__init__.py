"""The symbolic reasoning layer: a language model maps instruction + state to a relation (or coordinates).

``RelationReasoner(backend).decide(instruction, state) -> RelationDecision`` (the LLM+DL method) and
``CoordinateReasoner(backend).predict(instruction, state) -> CoordinateDecision`` (the LLM-only baseline).
"""

from nesyctl.symbolic.coordinates import CoordinateDecision, CoordinateReasoner
from nesyctl.symbolic.reasoner import ReasonerOptions, RelationDecision, RelationReasoner

__all__ = ["CoordinateDecision", "CoordinateReasoner", "ReasonerOptions", "RelationDecision",
           "RelationReasoner"]
