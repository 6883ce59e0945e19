# Shared helpers of the tests that read recordings with other programs
# (tests/test_h5md_h5py.sh, tests/test_h5md_mdanalysis.sh).  Source after daemon_lib.sh.
#
#   h5_need MODULE PACKAGE    Debian's python3 can import MODULE, installing PACKAGE with
#                             apt-get (as root) when it cannot; else H5_WHY says why, returns 1
#   h5_record FILE            a sheared recording FILE (in the data directory) made through
#                             the daemon: positions, velocities, everything; the offset wraps
#                             and disks cross the top and bottom

# Debian's python3 (the one its python3-* packages belong to), not another on $PATH
H5_PY=/usr/bin/python3
H5_WHY=

h5_need() {
    local module=$1 pkg=$2
    [ -x "$H5_PY" ] || { H5_WHY="no $H5_PY (Debian's python3)"; return 1; }
    "$H5_PY" -c "import $module" 2> /dev/null && return 0
    [ "$(id -u)" = 0 ] || { H5_WHY="$pkg not installed and not root to install it"; return 1; }
    command -v apt-get > /dev/null 2>&1 || { H5_WHY="$pkg not installed and no apt-get"; return 1; }
    echo "# installing $pkg (apt-get)"
    local log=$DL_TMP/apt.log
    # a machine whose package lists are old or absent needs an update first
    if ! DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=300 install -y -q \
        --no-install-recommends "$pkg" > "$log" 2>&1 &&
        ! { apt-get -o DPkg::Lock::Timeout=300 update -q >> "$log" 2>&1 &&
            DEBIAN_FRONTEND=noninteractive apt-get -o DPkg::Lock::Timeout=300 install -y -q \
                --no-install-recommends "$pkg" >> "$log" 2>&1; }; then
        H5_WHY="apt-get install $pkg failed: $(tail -n 1 "$log")"
        return 1
    fi
    "$H5_PY" -c "import $module" 2> /dev/null ||
        { H5_WHY="$pkg installed, but 'import $module' fails"; return 1; }
}

# 120 disks sheared at gdot = 0.1 for 1600 steps (strain 1.6: the offset passes L once),
# a frame every 10 steps.  A few seconds.
h5_record() {
    dl_open rec
    dl_cmd rec "set-n 120"
    dl_cmd rec "prepare"
    dl_cmd rec "set-rate 0.1"
    dl_cmd rec "record start $1 every=10 what=all"
    dl_check "record start $1" dl_prefix "$DL_REPLY" "ok file=$1 "
    dl_cmd rec "run steps=1600"
    dl_cmd rec "wait"
    dl_check "run + wait" dl_prefix "$DL_REPLY" "ok finished=1"
    dl_cmd rec "record stop"
    dl_check "record stop: 160 samples" dl_prefix "$DL_REPLY" "ok file=$1 samples=160"
    dl_close rec
}
