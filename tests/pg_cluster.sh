#!/usr/bin/env bash
# A throw-away PostgreSQL cluster for the registry tests (a ctest fixture):
#   pg_cluster.sh start DIR   initdb into DIR/data, pg_ctl start with its unix
#                             socket in DIR/sock and no TCP (listen_addresses='')
#   pg_cluster.sh stop DIR    stop it and remove DIR
# DIR/status says "running" or why there is no cluster ("none: ..."), which the
# tests read to skip with that note. A stale cluster of a killed run is stopped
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

stop_cluster() {
  if [[ -n "$bin" && -f "$dir/data/postmaster.pid" ]]; then
    as_pg "$bin/pg_ctl" -D "$dir/data" -m immediate -w stop >/dev/null 2>&1 || true
  fi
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
    mkdir -p "$dir/data" "$dir/sock"
    [[ "$(id -u)" == 0 ]] && chown -R postgres: "$dir"
    chmod 700 "$dir/data"
    if ! as_pg "$bin/initdb" -D "$dir/data" -A trust -U postgres -E UTF8 --no-sync \
      >"$dir/initdb.log" 2>&1; then
      cat "$dir/initdb.log" >&2
      echo "pg_cluster: initdb failed" >&2
      exit 1
    fi
    if ! as_pg "$bin/pg_ctl" -D "$dir/data" -l "$dir/server.log" -w -t 60 \
      -o "-c listen_addresses='' -k $dir/sock -c fsync=off -c max_connections=60" start \
      >/dev/null; then
      cat "$dir/server.log" >&2
      echo "pg_cluster: pg_ctl start failed" >&2
      exit 1
    fi
    echo "running" >"$dir/status"
    echo "pg_cluster: PostgreSQL running in $dir (socket $dir/sock)"
    ;;
  *)
    echo "usage: pg_cluster.sh start|stop DIR" >&2
    exit 2
    ;;
esac
