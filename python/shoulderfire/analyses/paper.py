"""Rerun the paper's study: Table 1, one-at-a-time +-50 % on K1, K2, C1, C2, and
the spread of the impact point at 100 m beside the paper's numbers."""
from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Dict, Optional

from ..inputs.burst import Burst
from ..inputs.params import Params
from ..solve.simulation import simulate
from .sensitivity import OATResult, oat

#: The paper's spreads at 100 m (m) from +-50 % of each parameter (its Figure 5 text).
PAPER_SPREAD_M = {"K1": 0.0237, "K2": 0.0063, "C1": 0.0698, "C2": 0.3496}


@dataclass(frozen=True)
class PaperComparison:
    oat: OATResult
    paper_spread: Dict[str, float]
    figures: Dict[str, str]

    @property
    def paper_ranking(self):
        return sorted(self.paper_spread, key=lambda n: -self.paper_spread[n])

    @property
    def ranking_agrees(self) -> bool:
        return list(self.oat.ranking) == self.paper_ranking

    def table(self) -> str:
        """Side-by-side text table: our spread and rank, the paper's spread and rank."""
        ours = {n: i + 1 for i, n in enumerate(self.oat.ranking)}
        theirs = {n: i + 1 for i, n in enumerate(self.paper_ranking)}
        lines = [f"Spread of the impact point at {self.oat.range_m:g} m, each parameter +-50 % (others at Table 1)",
                 "",
                 f"  {'param':<6}{'shoulderfire (m)':>18}{'rank':>6}{'paper (m)':>12}{'rank':>6}{'ratio':>8}",
                 ]
        for n in self.oat.names:
            # A sweep with a failed solve has no spread and no rank (OATResult.failed).
            spread, rank = (f"{self.oat.spread[n]:.4f}", str(ours[n])) if n in ours else ("failed", "-")
            ratio = f"{self.oat.spread[n] / self.paper_spread[n]:.2f}" if n in ours else "-"
            lines.append(f"  {n:<6}{spread:>18}{rank:>6}{self.paper_spread[n]:>12.4f}{theirs[n]:>6}{ratio:>8}")
        lines += ["",
                  f"  ranking: shoulderfire {' > '.join(self.oat.ranking)}; paper {' > '.join(self.paper_ranking)}"
                  f" ({'same' if self.ranking_agrees else 'DIFFERENT'})",
                  "  The paper does not give its F(t), so magnitudes are not expected to match; "
                  "the ranking and the method are."]
        if self.oat.failed():
            lines.append(f"  {', '.join(self.oat.failed())}: a solve of the sweep failed ({self.oat.n_failed} in all; "
                         "raise max_steps or loosen rtol), so it is not ranked")
        return "\n".join(lines)


def reproduce(outdir: Optional[str] = ".", params: Optional[Params] = None, burst: Optional[Burst] = None,
              points: int = 21, threads: Optional[int] = None, **solve_kw: Any) -> PaperComparison:
    """Run the paper's sensitivity study; write Figure 3 and Figure 5 PNGs to ``outdir``
    (``None``: no figures). Returns the comparison (see :meth:`PaperComparison.table`)."""
    import numpy as np

    res = oat(params, burst, names=tuple(PAPER_SPREAD_M), span=0.5, points=points, range_m=100.0,
              threads=threads, **solve_kw)
    figures: Dict[str, str] = {}
    if outdir is not None:
        from ..plots import plotting

        os.makedirs(outdir, exist_ok=True)
        t_end = simulate(params, burst, **solve_kw).t_end  # the given t_end, or the one that follows the burst
        kw = {k: v for k, v in solve_kw.items() if k != "t_end"}
        fine = simulate(params, burst, t_end=t_end, t_eval=np.linspace(0, t_end, 1501), **kw)
        figures["figure3"] = plotting.save(plotting.plot_trajectory(fine, ("recoil", "velocity", "pitch"),
                                                                   title="Figure 3: simulated recoil and pitch"),
                                           os.path.join(outdir, "figure3.png"))
        plt = plotting._pyplot()
        fig, axes = plt.subplots(1, 2, figsize=(11, 4), layout="constrained")
        plotting.plot_oat(res, ax=axes[0], title="Figure 5: sensitivity curves")
        plotting.plot_tornado(res, ax=axes[1], reference=PAPER_SPREAD_M, title="Spread at 100 m")
        figures["figure5"] = plotting.save(fig, os.path.join(outdir, "figure5.png"))
    return PaperComparison(oat=res, paper_spread=dict(PAPER_SPREAD_M), figures=figures)
