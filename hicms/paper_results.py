"""The paper's published numbers, for the report to set beside ours (the paper's scalability table).

``SCALABILITY[mode][K][algorithm]`` is the table "Different algorithms' performance under different the number
of domains": total completed missions with K domains, in Mode 1 (``common``) and Mode 2 (``burst``, with its
common/burst split). Copied as published, slips included: K = 5 HICMS Mode 2 reads 17070 (12701/4377), whose
parts sum to 17078.
"""

from __future__ import annotations

from typing import NamedTuple

# the experiments (conf/experiment) of the paper's figures and table, in the order the paper shows them
PAPER_EXPERIMENTS = (
    "convergence",
    "sgl_rate",
    "battery",
    "burst_rate",
    "burst_survival",
    "cm_count",
    "scalability",
)


class Completed(NamedTuple):
    """Completed missions: the total and, in Mode 2, its common and burst parts."""

    total: int
    common: int | None = None
    burst: int | None = None


PAPER_ALGORITHMS = ("hicms", "idms", "ncms", "icms", "bts")

_MODE1 = {
    2: (5395, 3977, 4954, 5370, 2462),
    3: (10927, 8718, 8794, 9167, 6006),
    4: (15398, 13587, 12700, 14497, 10161),
    5: (20566, 17338, 15973, 17040, 11737),
    6: (21071, 18258, 16824, 18120, 12583),
}
_MODE2 = {
    2: ((4838, 4002, 836), (3591, 2844, 747), (4396, 3577, 819), (4426, 3464, 962), (2405, 2078, 327)),
    3: ((10367, 7150, 3217), (8294, 5684, 2610), (8150, 5924, 2226), (9114, 5961, 3153), (5326, 3965, 1361)),
    4: (
        (14229, 10557, 3672),
        (13125, 8689, 4436),
        (11818, 8161, 3657),
        (13714, 9436, 4278),
        (8698, 6391, 2307),
    ),
    5: (
        (17070, 12701, 4377),
        (15124, 10110, 5014),
        (14101, 9746, 4355),
        (15586, 11182, 4404),
        (9953, 7476, 2477),
    ),
    6: (
        (18347, 13704, 4643),
        (16641, 11576, 5065),
        (15300, 10690, 4610),
        (15607, 10953, 4654),
        (11012, 8367, 2645),
    ),
}

SCALABILITY: dict[str, dict[int, dict[str, Completed]]] = {
    "common": {
        k: {a: Completed(v) for a, v in zip(PAPER_ALGORITHMS, row, strict=True)} for k, row in _MODE1.items()
    },
    "burst": {
        k: {a: Completed(*v) for a, v in zip(PAPER_ALGORITHMS, row, strict=True)} for k, row in _MODE2.items()
    },
}
