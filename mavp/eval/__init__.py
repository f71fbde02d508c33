"""``mavp eval``: the thesis' studies rerun on our stack, side by side with its numbers (issue 6).

:mod:`~mavp.eval.campaign` (campaign schema, expansion into runs), :mod:`~mavp.eval.realism` (the mismatched
plant), :mod:`~mavp.eval.runner` (process pool of lock-stepped ``mavp sim`` runs, resumable),
:mod:`~mavp.eval.derive` (per-run figures from the truth: eval.json), :mod:`~mavp.eval.aggregate` (rows,
groups, tables), :mod:`~mavp.eval.thesis` (the thesis' numbers and our targets), :mod:`~mavp.eval.figures`,
:mod:`~mavp.eval.report`, :mod:`~mavp.eval.pregen` (Table IV's pre-generated baseline), :mod:`~mavp.eval.cli`.
"""
