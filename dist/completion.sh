#!/usr/bin/env bash
# completion.sh TOOL: a bash completion script for one vpgmm tool, made from its --help (and each
# subcommand's --help), so options stay in step with the code. Installed as
# share/bash-completion/completions/TOOL, which bash-completion loads on first use.
set -euo pipefail
tool=$1
name=$(basename "$tool")
fn=_vpgmm_$(echo "$name" | tr -c 'a-zA-Z0-9\n' _)
# Options: -x and --long tokens at the start of an option line (CLI11: "  -o,--output TEXT").
opts() { "$@" --help 2>/dev/null | sed -n 's/^  \(-[^ ]*\).*/\1/p' | tr ',' '\n' | grep -E '^-' | sort -u | tr '\n' ' '; }
subs=$("$tool" --help 2>/dev/null | sed -n '/^Subcommands:/,/^$/p' | sed -n 's/^  \([a-z][a-z0-9-]*\) .*/\1/p' | tr '\n' ' ')
main_opts=$(opts "$tool")
echo "# bash completion for $name (generated from its --help by vpgmm's dist/completion.sh)"
echo "$fn() {"
echo '    local cur=${COMP_WORDS[COMP_CWORD]} sub="" i'
if [ -n "$subs" ]; then
    echo "    local subs=\"$subs\""
    echo '    for ((i = 1; i < COMP_CWORD; i++)); do'
    echo '        case " $subs " in *" ${COMP_WORDS[i]} "*) sub=${COMP_WORDS[i]}; break ;; esac'
    echo '    done'
fi
echo '    local words'
echo '    case $sub in'
for s in $subs; do
    echo "        $s) words=\"$(opts "$tool" "$s")\" ;;"
done
echo "        *) words=\"$main_opts${subs:+ $subs}\" ;;"
echo '    esac'
# Options on "-..."; otherwise subcommands (when none is given yet), else files.
echo '    if [[ $cur == -* ]]; then'
echo '        COMPREPLY=($(compgen -W "$words" -- "$cur"))'
if [ -n "$subs" ]; then
    echo '    elif [ -z "$sub" ]; then'
    echo '        COMPREPLY=($(compgen -W "$subs" -- "$cur"))'
fi
echo '    else'
echo '        COMPREPLY=($(compgen -f -- "$cur"))'
echo '    fi'
echo '}'
echo "complete -o filenames -o bashdefault -F $fn $name"
