"""WEG-style datasets: schema, scene extraction, annotation UI, parser training, evaluation."""

from annotate.errors import AnnotateError

__all__ = ["AnnotateError"]
