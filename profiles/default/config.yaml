# Default profile: picked up automatically when snakemake runs in this folder.
cores: 2
printshellcmds: true
show-failed-logs: true
rerun-incomplete: true
rerun-triggers: [mtime, params, input, code]
