# shellcheck shell=bash
# wait_until, for the end-to-end scripts and tests/systemd/e2e-nspawn.sh. Every wait is for a
# condition, with a deadline generous enough for a sanitizer build on a loaded machine (it only
# runs out when something is wrong).
# wait_until SECONDS CMD...: true once CMD succeeds, false if SECONDS pass first.
wait_until() {
  local deadline=$((SECONDS + $1))
  shift
  until "$@"; do
    ((SECONDS < deadline)) || return 1
    sleep 0.05
  done
}
