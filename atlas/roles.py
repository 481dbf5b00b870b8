"""Sensory / memory / motor / other roles of the 213 Oh et al. 2014 regions.

Wang et al. 2024 (Section 3.3) name examples only: sensory regions such as SSp, VISp, AUDp and AOB
take the input, motor regions such as MOp, the dentate nucleus (DN) and the motor nucleus of the
trigeminal (V) drive the output, and the hippocampus and the basal ganglia carry memory. Their
NET-31/46/49 (``atlas/data/bt_snn``) take input at AUDd/p/v, GU, ICd, ICe, LGv, MGd, MGv, AOB, AON,
CL and ARH and give output at MOp and MOs. The rule below contains all of these; it is applied in
this order, first match wins:

1. ``motor``: the motor cortex (MOp, MOs), the deep cerebellar nuclei (DN, FN, IP), the red nucleus
   (RN), the motor-related superior colliculus (SCm) and the cranial motor nuclei (V, VII, XII, AMB).
2. ``sensory``: primary and secondary sensory cortex (SSp-*, SSs, VIS*, AUD*, GU, VISC); the olfactory
   bulbs and anterior olfactory nucleus (MOB, AOB, AON); the thalamic relays of the sensory pathways
   (VPL, VPM, VPMpc, LGd, LGv, MGd, MGv, MGm) and the intralaminar CL (spinothalamic input; an input
   of NET-31); the arcuate nucleus ARH (senses circulating hormones; an input of NET-46); the sensory
   superior colliculus and the inferior colliculus (SCs, ICc, ICd, ICe); the hindbrain's sensory
   nuclei (trigeminal PSV, SPVC, SPVI, SPVO; solitary NTS; cochlear DCO, VCO; vestibular MV, SPIV,
   LAV, SUV; auditory NLL, SOC).
3. ``memory``: every region of the hippocampal formation (HPF), the striatum (STR) and the pallidum
   (PAL), plus the basal ganglia nuclei outside those divisions (STN, SNr, SNc).
4. ``other``: everything else.

Counts: 48 sensory, 11 motor, 34 memory, 120 other. The paper's hidden (intermediate) regions are
never motor; four are sensory here (MGd of NET-31, also flagged input; NLL of NET-46; MOB and
SSp-bfd of NET-49), so a sensory role marks a candidate input, not a forced one.

Override any of it: ``atlas.regions(roles={"CL": "other"})`` or ``atlas.load_connectome(roles=...)``;
or pass a whole rule ``role_rule=lambda acronym, division: ...`` to either.
"""

from __future__ import annotations

import re
from functools import cache

MOTOR = frozenset({"MOp", "MOs", "DN", "FN", "IP", "RN", "SCm", "V", "VII", "XII", "AMB"})
SENSORY_PATTERNS = (r"SSp-.*", r"VIS.*", r"AUD.*")
SENSORY = frozenset({
    "SSs", "GU",
    "MOB", "AOB", "AON",
    "VPL", "VPM", "VPMpc", "LGd", "LGv", "MGd", "MGv", "MGm", "CL",
    "ARH",
    "SCs", "ICc", "ICd", "ICe",
    "PSV", "SPVC", "SPVI", "SPVO", "NTS", "DCO", "VCO", "MV", "SPIV", "LAV", "SUV", "NLL", "SOC",
})
MEMORY_DIVISIONS = frozenset({"HPF", "STR", "PAL"})
MEMORY = frozenset({"STN", "SNr", "SNc"})


@cache
def default_role(acronym: str, division: str) -> str:
    """The role of one region (acronym, major division) under the rule in this module's docstring."""
    if acronym in MOTOR:
        return "motor"
    if acronym in SENSORY or any(re.fullmatch(p, acronym) for p in SENSORY_PATTERNS):
        return "sensory"
    if division in MEMORY_DIVISIONS or acronym in MEMORY:
        return "memory"
    return "other"
