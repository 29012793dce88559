"""Sentence encoders for R3M's language objective.

R3M embeds instructions with DistilBERT (mean of the last hidden states). Nothing can be downloaded
at run time, so:

* ``DistilBertText(path)`` -- a Hugging Face model folder on disk (e.g. a local copy of
  ``distilbert-base-uncased``), loaded with ``local_files_only=True``; mean-pooled last hidden state
  as R3M's ``LangEncoder``;
* ``HashedBagOfWords()`` -- the built-in fallback: each lower-cased word maps to a fixed Gaussian
  vector seeded by the sha256 of the word, and a sentence is the mean of its words' vectors
  (768-D, like DistilBERT). It captures word overlap only, no syntax; it keeps the objective
  runnable and deterministic without any model files.
"""

from __future__ import annotations

import hashlib
import re

import numpy as np
import torch

from h2r_base.errors import ConfigError


class HashedBagOfWords:
    """Deterministic bag-of-words sentence embedding (the fallback; see the module docstring)."""

    name = "hashed-bow"

    def __init__(self, dim: int = 768):
        self.dim = dim
        self._cache: dict[str, np.ndarray] = {}

    def _word(self, word: str) -> np.ndarray:
        if word not in self._cache:
            seed = int.from_bytes(hashlib.sha256(word.encode()).digest()[:8], "little")
            self._cache[word] = np.random.default_rng(seed).standard_normal(self.dim).astype(np.float32)
        return self._cache[word]

    def __call__(self, sentences: list[str]) -> torch.Tensor:
        rows = []
        for s in sentences:
            words = re.findall(r"[a-z0-9]+", s.lower())
            rows.append(np.mean([self._word(w) for w in words], axis=0) if words else np.zeros(self.dim, np.float32))
        return torch.from_numpy(np.stack(rows))


class DistilBertText:
    """A local Hugging Face encoder, mean-pooled like R3M's ``LangEncoder``."""

    def __init__(self, path: str):
        from pathlib import Path

        from transformers import AutoModel, AutoTokenizer

        if not Path(path).is_dir():
            raise ConfigError(f"text encoder {path}: not a local Hugging Face model folder (no such directory)")
        try:
            self.tokenizer = AutoTokenizer.from_pretrained(path, local_files_only=True)
            self.model = AutoModel.from_pretrained(path, local_files_only=True).eval()
        except (OSError, ValueError) as err:
            raise ConfigError(f"text encoder {path}: not a local Hugging Face model folder ({err})") from None
        self.name = f"hf:{path}"
        self.dim = self.model.config.hidden_size

    @torch.no_grad()
    def __call__(self, sentences: list[str]) -> torch.Tensor:
        enc = self.tokenizer(list(sentences), return_tensors="pt", padding=True)
        return self.model(**enc).last_hidden_state.mean(1)


def make_text_encoder(path: str | None):
    """``DistilBertText(path)`` when a path is given, else the hashed bag-of-words fallback."""
    return DistilBertText(path) if path else HashedBagOfWords()
