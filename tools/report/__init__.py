"""blastfield report: the engineering blast-vibration report of a finished run (docs/report.md).
Modules: run_data (reading a run folder), analysis (per-receiver figures), fits (attenuation
laws), standards (limits and verdicts), sac (SAC files), figures, html, cli (the command line)."""
