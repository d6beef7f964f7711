# bash completion for sidetrack                        -*- shell-script -*-
#
# Installed as share/bash-completion/completions/sidetrack. It asks the CLI
# itself, so it follows new commands and options without edits:
#   commands           the "commands:" list of `sidetrack --help`
#   options            the option lines of `sidetrack COMMAND --help`
#   option values      by the option's value name in that help:
#                        KEY=...    problem-file keys (`sidetrack keys --names`), then "="
#                                   (--set KEY=VALUE, --grid KEY=LO:HI:N[:log])
#                        METRIC...  metric names (`sidetrack keys --metrics --names`),
#                                   each item of a comma-separated list
#                        a|b|c      one of the words (--method, --sampling, --factors)
#                        DIR        directories; PATH, FILE, PATH|-  files
#                        A          NLopt algorithms
#   arguments          PROBLEM: *.ini files; RESULT.json: *.json; FILE: files

_sidetrack_bin() {
  local b=${COMP_WORDS[0]}
  # a path as typed (./build/sidetrack) or the one on PATH
  [[ $b == */* ]] && b=${b/#\~/$HOME}
  printf '%s' "$b"
}

_sidetrack_commands() {
  "$(_sidetrack_bin)" --help 2>/dev/null |
    awk '/^commands:/ {on = 1; next} on && /^  [a-z]/ {print $1} on && /^$/ {exit}'
}

# "NAME METAVAR" per option of a command ("-" when it takes no value)
_sidetrack_options() {
  "$(_sidetrack_bin)" "$1" --help 2>/dev/null |
    sed -n -E 's/^  (-[a-zA-Z], |    )--([a-z0-9-]+)( ([^ ]+))?.*/\2 \4/p' |
    awk '{print $1, ($2 == "" ? "-" : $2)}'
}

_sidetrack_args() { # the positional argument names from the usage line
  "$(_sidetrack_bin)" "$1" --help 2>/dev/null | sed -n -E '1s/^usage: sidetrack [a-z]+ (.*)\[OPTION\].*/\1/p'
}

_sidetrack_value() { # complete the value of an option with metavar $1
  local cur=$2
  case $1 in
  KEY=*)
    if [[ $cur != *=* ]]; then
      COMPREPLY=($(compgen -W "$("$(_sidetrack_bin)" keys --names 2>/dev/null)" -S = -- "$cur"))
      compopt -o nospace 2>/dev/null
    fi
    ;;
  METRIC*)
    # the item after the last comma of a list, the items before kept
    local head="" item=$cur
    [[ $cur == *,* ]] && head=${cur%,*}, item=${cur##*,}
    COMPREPLY=($(compgen -P "$head" -W "$("$(_sidetrack_bin)" keys --metrics --names 2>/dev/null)" -- "$item"))
    compopt -o nospace 2>/dev/null
    ;;
  DIR)
    COMPREPLY=($(compgen -d -- "$cur"))
    compopt -o filenames 2>/dev/null
    ;;
  A) COMPREPLY=($(compgen -W "cobyla neldermead sbplx bobyqa direct crs2 isres mlsl" -- "$cur")) ;;
  PATH* | FILE*)
    COMPREPLY=($(compgen -f -- "$cur"))
    compopt -o filenames 2>/dev/null
    ;;
  [a-z]*\|*) COMPREPLY=($(compgen -W "${1//|/ }" -- "$cur")) ;; # morris|sobol
  *) COMPREPLY=() ;;
  esac
}

_sidetrack() {
  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD - 1]}
  COMPREPLY=()
  if ((COMP_CWORD == 1)); then
    COMPREPLY=($(compgen -W "$(_sidetrack_commands) help --help --version" -- "$cur"))
    return
  fi
  local cmd=${COMP_WORDS[1]}
  if [[ $cmd == help ]]; then
    ((COMP_CWORD == 2)) && COMPREPLY=($(compgen -W "$(_sidetrack_commands)" -- "$cur"))
    return
  fi
  local opts name meta
  opts=$(_sidetrack_options "$cmd")
  [[ -z $opts ]] && return
  # bash splits --opt=VALUE at '=' (COMP_WORDBREAKS): words "--opt" "=" "VALUE"
  if [[ $cur == = || $prev == = ]]; then
    if [[ $cur == = ]]; then name=$prev cur=""; else name=${COMP_WORDS[COMP_CWORD - 2]}; fi
    meta=$(awk -v n="${name#--}" '$1 == n {print $2}' <<<"$opts")
    [[ $name == --* && -n $meta && $meta != - ]] && _sidetrack_value "$meta" "$cur"
    return
  fi
  # --opt=VALUE
  if [[ $cur == --*=* ]]; then
    name=${cur%%=*}
    meta=$(awk -v n="${name#--}" '$1 == n {print $2}' <<<"$opts")
    if [[ -n $meta && $meta != - ]]; then
      _sidetrack_value "$meta" "${cur#*=}"
      COMPREPLY=("${COMPREPLY[@]/#/$name=}")
    fi
    return
  fi
  # the value of the previous option
  if [[ $prev == -* ]]; then
    if [[ $prev == --* ]]; then
      meta=$(awk -v n="${prev#--}" '$1 == n {print $2}' <<<"$opts")
    else # -j
      meta=$("$(_sidetrack_bin)" "$cmd" --help 2>/dev/null |
        sed -n -E "s/^  ${prev}, --[a-z0-9-]+ ([^ ]+).*/\1/p")
    fi
    if [[ -n $meta && $meta != - ]]; then
      _sidetrack_value "$meta" "$cur"
      return
    fi
  fi
  if [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W "$(awk '{print "--" $1}' <<<"$opts")" -- "$cur"))
    return
  fi
  compopt -o filenames 2>/dev/null
  case $(_sidetrack_args "$cmd") in
  *PROBLEM*) COMPREPLY=($(compgen -f -X '!*.ini' -- "$cur") $(compgen -d -- "$cur")) ;;
  *RESULT.json*) COMPREPLY=($(compgen -f -X '!*.json' -- "$cur") $(compgen -d -- "$cur")) ;;
  *FILE*) COMPREPLY=($(compgen -f -- "$cur")) ;;
  esac
}
complete -F _sidetrack sidetrack
