# Sourced by compare_losses.sh, export_style.sh and train_style.sh (after they set $py and $top):
# `read_styles STYLE` sets `styles` to the styles one generator learns (train.py
# --style: one, a comma-separated list, or all; canonical order, space-separated)
# and `multi` to 1 when there are several (one file, an output per style), else "";
# `run_name STYLE` (after read_styles) prints the run folder's style part: "all",
# or the styles in canonical order joined by "+" (simple_surf+chalk).
read_styles() {
    styles=$("$py" -c 'import sys; sys.path.insert(0, sys.argv[1]); from p2p.data import parse_styles; print(*parse_styles(sys.argv[2]))' "$top" "$1")
    multi=$([ "$(wc -w <<<"$styles")" -gt 1 ] && echo 1 || echo "")
}
run_name() {
    if [ "$1" = all ]; then echo all; else tr ' ' '+' <<<"$styles"; fi
}
