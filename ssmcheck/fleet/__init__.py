"""`ssmcheck fleet`: many recordings audited on a Dask cluster, cached, one fleet report.

Owns: finding the recordings and their cells (discover), the content-addressed result cache
(cache), the work run on the Dask workers (tasks), the client-side scheduling (run), and the
fleet outputs (outputs, index, trend). It may import the audit core ONLY through
`ssmcheck.fleet.audit_api` (one adapter, so a move of the audit changes one file), plus
ssmcheck.status, ssmcheck.errors and the libraries (dask.distributed, pandas, pyarrow,
matplotlib). Nothing in ssmcheck imports this package except ssmcheck.cli.fleet.
"""
