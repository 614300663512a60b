#!/usr/bin/env bash
# A throw-away PostgreSQL cluster for the registry tests (a ctest fixture):
#   pg_cluster.sh start DIR   initdb into DIR/data, pg_ctl start with its unix
#                             socket in DIR/sock and no TCP (listen_addresses='')
#   pg_cluster.sh stop DIR    stop it and remove DIR
# DIR/status says "running" (DIR/socket: the socket's folder) or why there is
# no cluster ("none: ..."), which the tests read to skip with that note. A stale cluster of a killed run is stopped
# and removed first. As root (CI), the server runs as the `postgres` user.
set -uo pipefail
cmd="${1:-}"
dir="${2:-}"
if [[ -z "$cmd" || -z "$dir" ]]; then
  echo "usage: pg_cluster.sh start|stop DIR" >&2
  exit 2
fi
bin="$(ls -d /usr/lib/postgresql/*/bin 2>/dev/null | sort -V | tail -n 1)"

as_pg() {
  if [[ "$(id -u)" == 0 ]]; then
    runuser -u postgres -- "$@"
  else
    "$@"
  fi
}

# The cluster lives in DIR, or (when the postgres user cannot reach DIR, or
# DIR is too long for a unix socket path) in a private folder under /tmp whose
# name DIR/cluster records.
stop_cluster() {
  local c="$dir"
  [[ -f "$dir/cluster" ]] && c="$(cat "$dir/cluster")"
  if [[ -n "$bin" && -f "$c/data/postmaster.pid" ]]; then
    as_pg "$bin/pg_ctl" -D "$c/data" -m immediate -w stop >/dev/null 2>&1 || true
  fi
  [[ "$c" != "$dir" && "$c" == /tmp/abical-pg.* ]] && rm -rf "$c"
  rm -rf "$dir"
}

none() {
  mkdir -p "$dir"
  echo "none: $1" >"$dir/status"
  echo "pg_cluster: no PostgreSQL cluster ($1): the PostgreSQL tests skip"
  exit 0
}

case "$cmd" in
  stop)
    stop_cluster
    ;;
  start)
    stop_cluster
    [[ -n "$bin" && -x "$bin/initdb" ]] ||
      none "initdb not found under /usr/lib/postgresql/*/bin (Debian package postgresql)"
    if [[ "$(id -u)" == 0 ]] && ! id postgres >/dev/null 2>&1; then
      none "running as root and there is no postgres user to run the server"
    fi
    mkdir -p "$dir"
    c="$dir"
    if [[ "$(id -u)" == 0 ]] && ! runuser -u postgres -- test -x "$dir"; then c=""; fi
    [[ ${#dir} -gt 80 ]] && c=""
    if [[ -z "$c" ]]; then
      c="$(mktemp -d /tmp/abical-pg.XXXXXX)"
      echo "$c" >"$dir/cluster"
    fi
    mkdir -p "$c/data" "$c/sock"
    [[ "$(id -u)" == 0 ]] && chown -R postgres: "$c"
    chmod 700 "$c/data"
    if ! as_pg "$bin/initdb" -D "$c/data" -A trust -U postgres -E UTF8 --no-sync \
      >"$c/initdb.log" 2>&1; then
      cat "$c/initdb.log" >&2
      echo "pg_cluster: initdb failed" >&2
      exit 1
    fi
    if ! as_pg "$bin/pg_ctl" -D "$c/data" -l "$c/server.log" -w -t 60 \
      -o "-c listen_addresses='' -k $c/sock -c fsync=off -c max_connections=60" start \
      >/dev/null; then
      cat "$c/server.log" >&2
      echo "pg_cluster: pg_ctl start failed" >&2
      exit 1
    fi
    echo "$c/sock" >"$dir/socket"
    echo "running" >"$dir/status"
    echo "pg_cluster: PostgreSQL running in $c (socket $c/sock)"
    ;;
  *)
    echo "usage: pg_cluster.sh start|stop DIR" >&2
    exit 2
    ;;
esac
