# Presets (docs/model.md "Presets") against the daemon: the documented sets are exactly the
# presets the daemon knows; `set-param preset=NAME` sets exactly the documented keys and
# values (reply and get-param), `get-param preset` names the set; a later key makes it
# custom; on a prepared sample a preset follows the rule of `mass=` (empty sample); a
# checkpoint saved under a preset loads with it; the advised dt of each set.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_preset "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)
DOC=$SRC/docs/model.md
kv() { dl_kv "$DL_REPLY" "$1"; }

# "preset=NAME: key=value ..." lines of the document
grep '^preset=[a-z0-9-]*: ' "$DOC" >"$DL_TMP/sets"
dl_check "docs/model.md lists preset sets" test -s "$DL_TMP/sets"
sed 's/^preset=\([^:]*\):.*/\1/' "$DL_TMP/sets" >"$DL_TMP/names.doc"
dl_check "no preset is documented twice" test -z "$(sort "$DL_TMP/names.doc" | uniq -d)"

# same: value $1 equals $2 (numbers to 1e-15 relative, names exactly)
same() {
    awk -v a="$1" -v b="$2" 'BEGIN {
        num = "^[-+]?[0-9.]+([eE][-+]?[0-9]+)?$"
        if (a ~ num && b ~ num) { d = a - b; if (d < 0) d = -d; s = (a < 0 ? -a : a) + 1e-300
                                  exit !(d <= 1e-15 * s || d == 0) }
        exit !(a == b) }'
}

dl_check "daemon starts" dl_start || dl_finish
dl_open a

# the daemon's preset names: those its refusal lists
dl_cmd a "set-param preset=nope"
dl_check "unknown preset: err bad-argument" dl_prefix "$DL_REPLY" "err bad-argument "
names=$(printf '%s' "$DL_REPLY" | sed -n 's/.*one of \([a-z0-9|-]*\).*/\1/p' | tr '|' '\n' | sort)
dl_check "the daemon names its presets" test -n "$names"
dl_check "the documented presets are the daemon's ($(paste -s -d " " - <<<"$names"))" \
    test "$names" = "$(sort "$DL_TMP/names.doc")"
dl_cmd a "get-param preset"
dl_check "a fresh daemon is preset=literal" test "$(kv preset)" = literal

while read -r line; do
    name=${line%%:*}
    name=${name#preset=}
    pairs=${line#*: }
    doc_keys=$(for w in $pairs; do printf '%s ' "${w%%=*}"; done)
    dl_cmd a "set-param preset=$name"
    reply=$DL_REPLY
    dl_check "set-param preset=$name: ok preset=$name" dl_prefix "$reply" "ok preset=$name "
    got_keys=$(dl_keys "$reply" | sed 's/^preset //; s/ state .*//')
    dl_check "$name: the reply's keys are the documented ones (${got_keys})" \
        test "$got_keys " = "$doc_keys"
    dl_cmd a "get-param"
    all=$DL_REPLY
    bad=
    for w in $pairs; do
        k=${w%%=*} v=${w#*=}
        same "$(dl_kv "$reply" "$k")" "$v" || bad="$bad reply:$k"
        same "$(dl_kv "$all" "$k")" "$v" || bad="$bad get-param:$k=$(dl_kv "$all" "$k")"
    done
    dl_check "$name: every documented value is in effect${bad:+ (wrong:$bad)}" test -z "$bad"
    dl_check "$name: get-param says preset=$name" test "$(dl_kv "$all" preset)" = "$name"
    # the advised dt docs/model.md gives for the set (its table, to 3 digits)
    dl_cmd a "set-param dt=1"
    adv=$(kv dt_advised)
    want=$(case $name in literal) echo 0.197 ;; lammps2013) echo 0.161 ;; lammps2013-step) echo 0.032 ;; esac)
    dl_check "$name: dt_advised=$adv, docs/model.md ${want:-(none)}" \
        awk -v a="$adv" -v b="$want" 'BEGIN { d = a - b; exit !(b != "" && d < 0.0005 && d > -0.0005) }'
    dl_cmd a "set-param dt=0.01"
done <"$DL_TMP/sets"

# a later key wins and makes the set custom; an earlier one is overridden
dl_cmd a "set-param preset=lammps2013 gt=0.05"
dl_check "preset=lammps2013 gt=0.05: preset=custom gt=0.05" \
    test "$(kv preset)/$(kv gt)" = "custom/0.050000000000000003"
dl_cmd a "set-param gt=0.05 preset=lammps2013"
dl_check "gt=0.05 preset=lammps2013: the preset's gt=0 wins" test "$(kv preset)/$(kv gt)" = "lammps2013/0"

# on a prepared sample: the rule of mass= (an empty sample), for a preset too
dl_cmd a "set-n 200"
dl_cmd a "prepare"
dl_check "prepared under lammps2013" dl_has "$DL_REPLY" " state=ready "
dl_cmd a "set-param mass=sphere"
by_key=$(kv state)
dl_cmd a "prepare"
dl_cmd a "set-param preset=lammps2013"
dl_check "on a prepared sample: preset leaves state=$by_key as mass=sphere does" \
    test "$(kv state)" = "$by_key" -a "$by_key" = empty

# a checkpoint keeps the preset
dl_cmd a "set-param preset=lammps2013-step"
dl_cmd a "prepare"
dl_cmd a "set-rate 0.001"
dl_cmd a "run steps=50"
dl_cmd a "wait"
dl_cmd a "save p.h5"
dl_check "save under lammps2013-step" dl_prefix "$DL_REPLY" "ok file=p.h5 "
dl_cmd a "get-param"
saved=$(printf '%s' "$DL_REPLY" | sed 's/ step=.*//')
dl_cmd a "set-param preset=literal"
dl_cmd a "load p.h5"
dl_check "load" dl_prefix "$DL_REPLY" "ok file=p.h5 state=ready "
dl_cmd a "get-param"
dl_check "after the load: every parameter as saved, preset=lammps2013-step" \
    test "$(printf '%s' "$DL_REPLY" | sed 's/ step=.*//')" = "$saved" -a "$(kv preset)" = lammps2013-step

dl_stop
dl_finish
