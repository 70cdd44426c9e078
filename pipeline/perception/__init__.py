"""Perception: from sensor data to a knowledge base of objects and spatial relations."""

from pipeline.perception.relations import (
    Box,
    RelationError,
    build_kb,
    points_in_relation,
    relation_between,
    spatial_relations,
)

__all__ = [
    "Box",
    "RelationError",
    "build_kb",
    "points_in_relation",
    "relation_between",
    "spatial_relations",
]
