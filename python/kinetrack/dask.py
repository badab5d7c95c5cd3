# SPDX-License-Identifier: MIT
"""Evaluations and parameter studies on a Dask cluster (``distributed``).

Each (setting, object, variant) sequence is one task: the shard of the whole
evaluation that holds just that sequence, so a worker evaluates exactly what
``kinetrack eval --shard K/N`` would, and the gathered parts merge into the
result of the single-process evaluation (identical in every field but
timings). Workers share the model cache folder (``models=``, default
<dataset>/kinetrack_models); two workers that need the same model at once
are safe (one generates it, the other waits for and loads the same file).
Tasks of a worker that dies are rerun elsewhere by the scheduler.
"""

from __future__ import annotations

import os
from typing import Any, Dict, List, Optional, Sequence, Union

from . import EvaluationResult, _kinetrack, evaluate as _evaluate_locally

_VARIANTS = ["a_regular", "b_dynamiclight", "c_noisy", "d_occlusion"]


def _evaluate_sequence(dataset: str, objects: List[str], variants: List[str],
                       settings: Dict[str, Any], shard: int,
                       n_shards: int) -> bytes:
    # Runs on a worker; returns the lossless text of its part.
    result = _evaluate_locally(dataset, objects=objects, variants=variants,
                               shard=(shard, n_shards), **settings)
    return result._part.serialize()


def evaluate(dataset: Union[str, "os.PathLike[str]"],
             settings: Union[Dict[str, Any], Sequence[Dict[str, Any]]],
             client: Any, *, objects: Optional[Sequence[str]] = None,
             variants: Optional[Sequence[str]] = None,
             out: Optional[Union[str, "os.PathLike[str]"]] = None,
             retries: int = 1
             ) -> Union[EvaluationResult, List[EvaluationResult]]:
    """Evaluates objects x variants of an RBOT-layout dataset on a
    ``distributed.Client``.

    Args:
      dataset: the dataset folder, readable by every worker.
      settings: keywords of :func:`kinetrack.evaluate` (preset, modalities,
        region_options, ...), or a list of such dicts for a parameter study.
        ``shard`` and ``out`` are not settings here.
      client: a ``distributed.Client``.
      objects, variants: as for kinetrack.evaluate (default: all objects,
        the four RBOT variants).
      out: write the result here (results.csv, results.json, plots/), as
        ``kinetrack eval --out``; for a list of settings, one folder
        out/setting_<i> per setting.
      retries: extra attempts of a task whose worker raised (a worker that
        dies is handled by the scheduler, independently of this).

    Returns:
      The EvaluationResult, or one per setting for a list.
    """
    dataset = os.path.abspath(os.fspath(dataset))
    single = isinstance(settings, dict)
    all_settings = [dict(settings)] if single else [dict(s) for s in settings]
    for s in all_settings:
        for key in ("shard", "out", "objects", "variants"):
            if key in s:
                raise ValueError(f"kinetrack.dask.evaluate: '{key}' is not a "
                                 "setting here (it is an argument)")
    objects = list(objects) if objects else _kinetrack._dataset_objects(dataset)
    variants = list(variants) if variants else list(_VARIANTS)
    n_sequences = len(objects) * len(variants)
    futures = []
    for s in all_settings:
        futures.append([
            client.submit(_evaluate_sequence, dataset, objects, variants, s,
                          k, n_sequences, pure=False, retries=retries)
            for k in range(1, n_sequences + 1)])
    results = []
    for index, group in enumerate(futures):
        texts = client.gather(group)
        parts = [EvaluationResult(_kinetrack._EvaluationPart.parse(
            text, f"task {k + 1}")) for k, text in enumerate(texts)]
        merged = EvaluationResult.merge(
            parts, [f"task {k + 1}/{n_sequences}" for k in range(len(parts))])
        if out is not None:
            merged.write(os.path.join(os.fspath(out), f"setting_{index}")
                         if not single else out)
        results.append(merged)
    return results[0] if single else results
