# docs/protocol.md against the daemon: the documented commands (`### \`name\``) are exactly
# those `help` lists, each with the same usage line; every error word of core/error/error.h and
# every data stream is documented; and the "By hand" session (`> ` sent, `< ` expected
# prefix up to `...`) is replayed through `nc -U` against a live daemon.
source "$(dirname "$0")/daemon_lib.sh"
dl_init test_daemon_doc "$1"
SRC=$(cd "$(dirname "$0")/.." && pwd)
DOC=$SRC/docs/protocol.md
ERRH=$SRC/core/error/error.h

dl_check "docs/protocol.md exists" test -f "$DOC" || dl_finish
dl_check "daemon starts" dl_start || dl_finish

# ---- the command list ----
dl_oneshot help >"$DL_TMP/help"
head -1 "$DL_TMP/help" >"$DL_TMP/help.head"
n_help=$(dl_kv "$(cat "$DL_TMP/help.head")" lines)
grep '^# ' "$DL_TMP/help" >"$DL_TMP/help.lines"
dl_check "help: ok lines=K and K lines" test "$n_help" = "$(wc -l <"$DL_TMP/help.lines")"
awk '{print $2}' "$DL_TMP/help.lines" | sort >"$DL_TMP/names.help"
sed -n 's/^### `\([^`]*\)`$/\1/p' "$DOC" | sort >"$DL_TMP/names.doc"
dl_check "the document describes some commands" test -s "$DL_TMP/names.doc"
missing=$(comm -23 "$DL_TMP/names.help" "$DL_TMP/names.doc" | tr '\n' ' ')
extra=$(comm -13 "$DL_TMP/names.help" "$DL_TMP/names.doc" | tr '\n' ' ')
dl_check "every command of help is documented (missing: ${missing:-none})" test -z "$missing"
dl_check "every documented command exists (not in help: ${extra:-none})" test -z "$extra"
dl_check "no command is documented twice" test -z "$(uniq -d "$DL_TMP/names.doc")"

# ---- usage lines: "Usage: `NAME ARGS`" right under the heading = help's "NAME ARGS" ----
while read -r name; do
    doc_usage=$(awk -v h="### \`$name\`" '
        $0 == h { f = 1; next }
        f && /^### / { exit }
        f && /^Usage: `/ { sub(/^Usage: `/, ""); sub(/`$/, ""); print; exit }' "$DOC")
    help_usage=$(grep "^# ${name}[ ]" "$DL_TMP/help.lines" | sed 's/^# //; s/ -- .*//')
    dl_check "usage of $name: doc '$doc_usage' = help '$help_usage'" \
        test -n "$doc_usage" -a "$doc_usage" = "$help_usage"
done <"$DL_TMP/names.help"

# ---- error words and streams ----
words=$(sed -n 's/.*X([A-Z]*, *-[0-9]*, *"\([a-z-]*\)".*/\1/p' "$ERRH")
dl_check "core/error/error.h has error words" test -n "$words"
for w in $words internal; do
    dl_check "error word '$w' is in the error table" grep -q "^| \`$w\` |" "$DOC"
done
streams=$(dl_oneshot "subscribe nope every=1" | sed -n 's/.*(streams: *\(.*\))$/\1/p')
dl_check "the daemon names its streams" test -n "$streams"
for s in $streams; do
    dl_check "stream '$s' is documented" grep -q "^| \`$s\` | \`data $s " "$DOC"
done
for ev in finished stopped unstable dropped shutdown; do
    dl_check "event '$ev' is documented" grep -q "^| \`event $ev\` |" "$DOC"
done

# ---- the By hand session, replayed through nc -U ----
awk '/^## By hand/ { f = 1; next } f && /^```/ { if (in_block) exit; in_block = 1; next }
     in_block { print }' "$DOC" >"$DL_TMP/byhand"
n_send=$(grep -c '^> ' "$DL_TMP/byhand")
n_expect=$(grep -c '^< ' "$DL_TMP/byhand")
dl_check "the By hand session has lines to send ($n_send) and to expect ($n_expect)" \
    test "$n_send" -gt 10 -a "$n_expect" -ge "$n_send"
dl_check "the session uses nc -U" grep -q '^\$ nc -U ' "$DL_TMP/byhand"
if command -v nc >/dev/null; then
    dl_open h nc
else
    dl_note "nc not installed: replaying through socat"
    dl_open h
fi
lineno=0
while IFS= read -r l; do
    lineno=$((lineno + 1))
    case "$l" in
    "> "*)
        last_sent=${l#> }
        dl_send h "$last_sent"
        ;;
    "< "*)
        want=${l#< }
        want=${want%%...*}
        if dl_recv h 30 && dl_prefix "$DL_LINE" "$want"; then
            dl_check "by hand: after '$last_sent': '$want'" true
        else
            dl_check "by hand: after '$last_sent': expected '$want'" false
            echo "#    got: '${DL_LINE:0:200}'"
        fi
        ;;
    esac
done <"$DL_TMP/byhand"
dl_check "by hand: after the last line the daemon closes the connection (quit)" ! dl_recv h 10
dl_close h
dl_stop
dl_finish
