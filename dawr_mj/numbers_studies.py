"""The findings of the sweep studies README quotes, as Markdown made from the sweeps' tables.

`STUDIES` lists (block name, make, inputs): `make(context)` reads `context.sweep(NAME)` (the
results table of `scenarios/sweeps/NAME.yaml`, run or resumed) and returns the block's text;
`inputs` are the files it is made from, which the block's stamp hashes (`dawr_mj.numbers`).
"""

from __future__ import annotations

STUDIES: list = []
