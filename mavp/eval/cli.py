"""``mavp eval CAMPAIGN.yaml --out DIR [--jobs N]``: fly a campaign's seeded runs and report them beside
the thesis' numbers (register with ``app.command("eval", help=eval_campaign.__doc__)(eval_campaign)``)."""

from __future__ import annotations

import json
from pathlib import Path
from typing import Annotated

import typer

from mavp.schema import ConfigError


def eval_campaign(
    campaign: Annotated[Path, typer.Argument(help="campaign YAML (configs/campaigns/*.yaml, or your own)")],
    out: Annotated[Path, typer.Option("--out", help="output directory (runs/, report.md, figures, summary.json)")],
    jobs: Annotated[int, typer.Option(min=1, help="runs in parallel (each is three lock-stepped processes)")] = 2,
    seeds: Annotated[int | None, typer.Option(min=1, help="fly only the first SEEDS seeds of each case")] = None,
    report_only: Annotated[bool, typer.Option("--report-only", help="aggregate what is there, fly nothing")] = False,
    rederive: Annotated[bool, typer.Option(
        "--rederive", help="first recompute each finished run's eval.json from its truth.json (figures that a "
        "newer mavp derives)")] = False,
    pregenerated: Annotated[bool, typer.Option(help="Table IV: also run the pre-generated baseline")] = True,
    progress: Annotated[bool, typer.Option(help="show a progress bar")] = True,
) -> None:
    """Fly CAMPAIGN's runs (lock-step, JOBS at a time, resumable: runs with a complete metrics.json are
    skipped), then write DIR/report.md with tables and PNG figures beside the thesis' numbers."""
    from mavp.eval.campaign import expand, load_campaign
    from mavp.eval.report import write_campaign_report
    from mavp.eval.runner import run_all

    try:
        camp, path = load_campaign(campaign)
        if seeds is not None:
            camp = camp.model_copy(update={"seeds": tuple(camp.seed_list[:seeds])})
        specs = expand(camp, path)
    except ConfigError as exc:
        typer.echo(f"error: {exc}", err=True)
        raise typer.Exit(2) from None
    out.mkdir(parents=True, exist_ok=True)
    (out / "campaign.json").write_text(json.dumps(camp.model_dump(mode="json"), indent=1))
    stats: dict[str, object] = {"runs": len(specs), "flown": 0, "skipped": len(specs), "failed": [], "wall_s": 0.0}
    if not report_only:
        from mavp.sim.termination import sigterm_as_exit

        with sigterm_as_exit(workers=True):  # a SIGTERM stops the runs being flown (mavp.sim.termination)
            stats = run_all(specs, out, jobs=jobs, pass_plane_x=0.0 if camp.study == "VI-A" else None,
                            progress=progress)
            if camp.study == "V-B" and pregenerated:
                from mavp.eval.pregen import run_pregenerated

                run_pregenerated(camp, path, out, progress=progress)
        _log_wall(out, stats)
    done: list[Path] = []
    if rederive:
        from mavp.eval.runner import derive_run, run_done

        done = [out / s.rel_dir for s in specs if run_done(out / s.rel_dir)]
        for d in done:
            derive_run(d, 0.0 if camp.study == "VI-A" else None)
    report = write_campaign_report(camp, out)
    typer.echo(json.dumps({k: stats[k] for k in ("runs", "flown", "skipped", "wall_s")}))  # the first line: JSON
    if rederive:
        typer.echo(f"rederived: {len(done)} runs")
    for f in stats.get("failed") or []:  # type: ignore[attr-defined]
        typer.echo(f"failed: {f}", err=True)
    typer.echo(f"report: {report}")


def _log_wall(out: Path, stats: dict[str, object]) -> None:
    """Append this invocation's wall time to DIR/wall_times.json (resumed campaigns add up)."""
    p = out / "wall_times.json"
    log = json.loads(p.read_text()) if p.exists() else []
    log.append({k: stats[k] for k in ("runs", "flown", "skipped", "wall_s")})
    p.write_text(json.dumps(log, indent=1))
