"""Language side of nesyctl: a seeded instruction generator, a keyword baseline and parse evaluation."""

from nesyctl.language.evaluation import (
    PARSE_STATE,
    ParseEvaluation,
    evaluate_parser,
    load_instructions,
    timed,
)
from nesyctl.language.generator import CATEGORIES, SPLITS, generate, normalized_key
from nesyctl.language.keyword_baseline import KeywordRelationParser

__all__ = ["CATEGORIES", "PARSE_STATE", "SPLITS", "KeywordRelationParser", "ParseEvaluation",
           "evaluate_parser", "generate", "load_instructions", "normalized_key", "timed"]
