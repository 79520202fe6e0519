"""``dvsc campaign FILE --out DIR``: :func:`run_campaign`, resumable, on Dask.

Order of work, so that a mistake costs nothing: the output path is checked
(:func:`dvsc._fs.check_out_dir`), the file and its ``[campaign]`` are
validated (every problem at once, key paths), the memory of one chunk and the
size of the store are estimated and refused when too large, and only then
are the design points computed and the chunks run.

Resuming: ``OUT/campaign/`` is locked for the run (a second run on it fails
at once). If it holds the store of this very campaign (same file bytes, dvsc
version and layout: the campaign key), the chunks whose marker verifies are
kept and only the others run; a store of another campaign is refused unless
``restart=True`` (``--restart``) discards it. The same command after a kill at
any moment therefore finishes the campaign, and the store equals that of an
uninterrupted run.
"""

from __future__ import annotations

import os
import shutil
import time
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any, Callable, ClassVar

import numpy as np

from .._format import num, percent, quantity
from .._fs import check_out_dir, lock
from .._result import Result
from ..errors import InputError
from .engine import Progress, execute, local_cluster
from .load import load_campaign
from .dual_plan import plan_dual_campaign
from .plan import plan_campaign
from .store import MARKERS_NAME, STORE_NAME, campaign_key, create_store, open_results, store_key, verified_chunks
from .summary import summarise

__all__ = ["run_campaign", "CampaignResult", "CAMPAIGN_DIR", "ENGINES"]

#: The campaign's folder under ``--out``.
CAMPAIGN_DIR = "campaign"
ENGINES = ("dask", "local")


@dataclass(frozen=True, repr=False)
class CampaignResult(Result):
    """A finished campaign: where its results are and what they say.

    Attributes
    ----------
    out : Path
        ``OUT/campaign``: ``store.zarr``, ``chunks/``, ``figures/``, ``summary.json``, ``index.html``.
    summary : dict
        The content of ``summary.json`` (:func:`dvsc.campaign.summary.summarise`, plus ``run``).
    chunks, computed, kept, rejected : int
        Chunks in all, run now, kept from an earlier run (verified), whose marker failed verification.
    seconds : float
        Wall time of the chunks run now.
    dashboard : str or None
        The Dask dashboard's link, when there was one.
    extra : dict
        ``records``: each chunk's completion record (:func:`dvsc.campaign.runs.run_chunk`);
        ``plan``: the :class:`~dvsc.campaign.plan.CampaignPlan`.

    Examples
    --------
    >>> r = CampaignResult(Path("out/campaign"), {"runs": 8, "unstable": None, "metrics": {}}, 2, 2, 0, 0, 1.0, None)
    >>> r.store.name
    'store.zarr'
    """

    _plot_kind: ClassVar[str] = "campaign"

    out: Path
    summary: dict
    chunks: int
    computed: int
    kept: int
    rejected: int
    seconds: float
    dashboard: str | None = None
    extra: dict = field(default_factory=dict, metadata={"json": False})

    @property
    def store(self) -> Path:
        """The Zarr store."""
        return self.out / STORE_NAME

    def dataset(self) -> Any:
        """The results as an :class:`xarray.Dataset` (lazy)."""
        return open_results(self.store)

    def text(self) -> str:
        """A few readable lines: runs, each metric's percentiles and worst case, instability."""
        s = self.summary
        lines = [f"{num(s['runs'])} runs in {self.chunks} chunks ({self.computed} run now, {self.kept} kept"
                 f"{f', {self.rejected} recomputed' if self.rejected else ''}) in {quantity(self.seconds, 's')}"]
        for m, d in s["metrics"].items():
            u = d["unit"]
            p = d["percentiles"]

            def q(v: Any) -> str:
                return "-" if v is None else (quantity(v, u) if u else num(v))

            lines.append(f"  {m}: 50 % {q(p['50'])}, 95 % {q(p['95'])}, 99.9 % {q(p['99.9'])}, worst "
                         f"{q(d['worst']['value']) if d['worst'] else '-'}")
        if s.get("unstable") is not None:
            lines.append(f"  not stable: {s['unstable']['runs']} runs ({percent(100 * s['unstable']['fraction'])})")
        if s.get("controller"):
            lines.append(f"  {s['controller']}")
        lines += [f"  warning: {w}" for w in s.get("warnings", ())]
        head = s.get("headline")
        by = s.get("factors", {}).get("controller", {}).get(head) if head else None
        for row in by or ():  # a two-actuator campaign: the controllers side by side
            u = s["metrics"][head]["unit"]
            pitch = s.get("track_pitch") if head == "three_sigma_pes" else None

            def q2(v: Any) -> str:
                if v is None:
                    return "-"
                return (quantity(v, u) if u else num(v)) + (f" ({percent(100 * v / pitch)} of track)" if pitch else "")

            lines.append(f"  {row['value']}: {head} 50 % {q2(row['p50'])}, 95 % {q2(row['p95'])}, worst "
                         f"{q2(row['worst'])}")
        return "\n".join(lines)

    def to_dict(self) -> dict:
        return {"out": str(self.out), "summary": self.summary, "chunks": self.chunks, "computed": self.computed,
                "kept": self.kept, "rejected": self.rejected, "seconds": self.seconds, "dashboard": self.dashboard}


def _discard(cdir: Path) -> None:
    for p in (cdir / STORE_NAME, cdir / MARKERS_NAME):
        shutil.rmtree(p, ignore_errors=True)


def _recover(cdir: Path) -> None:
    """Remove stores half-made by a killed run (their names start with ``.store.zarr.partial-``)."""
    for p in cdir.glob(f".{STORE_NAME}.partial-*"):
        shutil.rmtree(p, ignore_errors=True)


def _values(store: Path, metrics: tuple) -> dict[str, np.ndarray]:
    import zarr  # optional dependency (the campaign extra)

    g = zarr.open_group(str(store), mode="r")
    return {m: np.asarray(g[m][...]) for m in metrics}


def run_campaign(path: str | Path, out: str | Path, *, scheduler: str | None = None, workers: int | None = None,
                 client: Any = None, engine: str = "dask", restart: bool = False,
                 progress: Callable[[Progress], None] | None = None, say: Callable[[str], None] | None = None
                 ) -> CampaignResult:
    """``dvsc campaign FILE --out DIR``: run (or resume) the file's ``[campaign]`` and summarise it.

    Parameters
    ----------
    path : str or Path
        The design file (TOML) with a ``[campaign]``: one actuator (:mod:`dvsc.project.schema_campaign`) or two
        (a ``[dual_stage]`` file, :mod:`dvsc.project.schema_campaign_dual`: members x seeds x controllers of the
        design ``dvsc design`` chooses, reused from ``out/.cache`` when it was computed for this very file). A file
        with ``[rules]`` runs its rules DVSC (:mod:`dvsc.campaign.rules_plan`, from or into ``out/.cache``).
    out : str or Path
        Output directory; the campaign goes to ``out/campaign/``.
    scheduler : str, optional
        Address of an existing Dask scheduler (``tcp://host:port``), used unchanged; every
        worker must have this dvsc and see ``out`` at the same path.
    workers : int, optional
        Workers of the in-process LocalCluster (default: the usable cores).
    client : distributed.Client, optional
        A client to use as it is (not closed here); overrides ``scheduler`` / ``workers``.
    engine : {"dask", "local"}
        ``"local"`` runs the chunks in this process, one after another (no Dask).
    restart : bool
        Discard a store of another campaign (or this one) in ``out/campaign`` and start afresh.
    progress : callable, optional
        Called with a :class:`~dvsc.campaign.engine.Progress` at the start and after each chunk.
    say : callable, optional
        Called with short messages (what is being done, the dashboard's link).

    Returns
    -------
    CampaignResult

    Raises
    ------
    InputError
        ``out`` is not a directory; another run holds ``out/campaign``; it holds another campaign
        (without ``restart``); the scheduler does not answer; a worker runs another dvsc or does not
        see the store; a bad ``engine`` or ``workers``.
    DesignFileError
        Every problem of the file and of ``[campaign]``; a chunk over the memory limit or a store
        larger than the free disk space (with the estimates).
    ChunkFailed
        A chunk's simulation raised (the message names the chunk).

    Examples
    --------
    >>> run_campaign("x.toml", "out", engine="threads")
    Traceback (most recent call last):
    ...
    dvsc.errors.InputError: engine must be one of dask, local; got 'threads'
    """
    if engine not in ENGINES:
        raise InputError(f"engine must be one of {', '.join(ENGINES)}; got {engine!r}")
    say = say or (lambda s: None)
    out = check_out_dir(out)
    inp = load_campaign(path)
    key = campaign_key(inp.file_sha256)
    cdir = out / CAMPAIGN_DIR
    check_out_dir(cdir, what="--out/campaign")
    os.makedirs(cdir, exist_ok=True)
    with lock(cdir, wait=False):
        store, markers = cdir / STORE_NAME, cdir / MARKERS_NAME
        _recover(cdir)
        held = store_key(store) if store.exists() else None
        if store.exists() and held != key and not restart:
            raise InputError(f"{cdir} holds {'another campaign' if held else 'an unreadable store'} (another file, an "
                             "edited one or another dvsc version); give --restart to discard it, or another --out")
        if restart:
            _discard(cdir)
        kw = dict(key=key, store=str(store), markers=str(markers), say=say, free_bytes=shutil.disk_usage(cdir).free)
        # a two-actuator file: members x seeds x controllers of the design `dvsc design` chose (cached in out/.cache)
        if inp.kind == "dual":
            plan = plan_dual_campaign(inp, out=out, **kw)
        elif getattr(inp.spec, "rules", None) is not None:  # THE rules DVSC (cached in out/.cache), not [dvsc]
            from .rules_plan import plan_rules_campaign

            plan = plan_rules_campaign(inp, out=out, **kw)
        else:
            plan = plan_campaign(inp, **kw)
        c = plan.common
        say(plan.summary())
        if not store.exists():
            shutil.rmtree(markers, ignore_errors=True)
            create_store(plan, store)
        markers.mkdir(exist_ok=True)
        kept, rejected = verified_chunks(plan)
        todo = [i for i in range(c.n_chunks) if i not in kept]
        if kept:
            say(f"resuming: {len(kept)} of {c.n_chunks} chunks kept (verified)"
                + (f", {len(rejected)} rejected" if rejected else ""))
        own = None
        cl = None
        link = None
        n_workers = None
        if engine == "dask" and todo:
            if client is not None:
                cl = client
            elif scheduler is not None:
                from .engine import connect

                cl = connect(scheduler)
            else:
                say("starting a local Dask cluster")
                own = local_cluster(workers)
                cl = own[1]
            link = getattr(cl, "dashboard_link", None)
            if link:
                say(f"Dask dashboard: {link}")
            n_workers = len(cl.scheduler_info(n_workers=-1).get("workers", {}))
        runs_kept = sum(c.runs_in(i) for i in kept)
        state = {"done": len(kept), "runs": runs_kept, "new": 0}
        t0 = time.perf_counter()

        def tick(rec: dict | None) -> None:
            if rec is not None:
                state["done"] += 1
                state["runs"] += rec["runs"]
                state["new"] += rec["runs"]
            if progress is not None:
                progress(Progress(state["done"], c.n_chunks, state["runs"], plan.runs, state["new"],
                                  time.perf_counter() - t0))

        tick(None)
        try:
            records = execute(c, todo, client=cl if engine == "dask" else None, on_done=tick)
        finally:
            if own is not None:
                own[1].close()
                own[0].close()
            elif cl is not None and client is None:
                cl.close()
        seconds = time.perf_counter() - t0
        done, bad = verified_chunks(plan)
        if len(done) != c.n_chunks:
            raise InputError(f"{c.n_chunks - len(done)} chunk(s) of {cdir} have no valid marker after the run "
                             "(another process changed the store?); run the command again")
        say("summarising")
        values = _values(store, c.metrics)
        doc = summarise(values, plan.coords, plan.units,
                        design_errors={f"alpha={d.alpha:g}, rho={d.rho:g}, phi={d.phi:g}": d.error
                                       for d in plan.designs if d.error})
        doc.update(name=inp.spec.name, design_file=str(inp.spec.path), key=key, units=plan.units,
                   seed_rule=plan.seed_rule,
                   member_changes={n: ch for n, ch in zip(plan.coords["member"], plan.member_changes)},
                   warnings=list(plan.warnings),
                   run={"chunks": c.n_chunks, "computed": len(todo), "kept": len(kept), "rejected": len(rejected),
                        "seconds": seconds, "steps": plan.steps, "engine": engine if engine == "local" else (
                            f"Dask ({n_workers} workers)" if n_workers else "Dask"),
                        "store": str(store), "chunk_bytes": plan.chunk_bytes, "store_bytes": plan.store_bytes},
                   **plan.about)
        from .output import write_outputs  # drawing imports matplotlib

        write_outputs(cdir, doc)
    return CampaignResult(cdir, doc, c.n_chunks, len(todo), len(kept), len(rejected), seconds, link,
                          {"records": records, "plan": plan})
