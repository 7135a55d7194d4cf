"""The figures of README.md and docs/*.md: producers that run the project's commands and
store what they measured in docs/figures.json, and renderers that write each
`<!-- figures:NAME -->` ... `<!-- /figures:NAME -->` block from that file.

    python docs/regenerate.py --list
    python docs/regenerate.py [--only NAME ...] [--all] [--render-only]

Modules: registry (the two tables, PRODUCERS and BLOCKS), context (how producers run
commands), markers (finding and rewriting blocks), fmt (number formatting), and the producers
and renderers grouped by package: p_constitutive/r_constitutive, p_continuum/r_continuum,
p_dem/r_dem, p_bench/r_bench, p_project/r_project.
"""
