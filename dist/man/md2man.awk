# md2man.awk: docs/*.md (the subset rheod's docs use) to a man page body in troff -man.
# SPDX-License-Identifier: GPL-3.0-or-later
#
#   awk -f md2man.awk -v title=NAME -v section=7 -v date=YYYY-MM-DD -v version=V \
#       -v summary="one line" [-v from="## Heading" -v upto="## Heading"]
#       [-v headfile=FILE] [-v tailfile=FILE] FILE.md
#
# Writes .TH and NAME from the variables, then FILE's text: "## X" a section (.SH, upper
# case), "### X" and deeper a subsection (.SS); paragraphs; ``` blocks as unfilled
# literal text; "- " and "1. " lists; tables as tagged paragraphs (first cell the tag, the
# other cells "header: cell", or the cell alone in a two-column table); `code` and **bold**
# in bold, [text](link) as its text.  The document's own "# Title" is dropped.  With from
# (and upto), only the lines from the heading `from` up to, not including, `upto` are
# converted (the heading itself too).  headfile and tailfile are troff written by hand, copied
# before and after the converted text.  POSIX awk (mawk): no gensub, no backreferences.

function copy(file,    l) {
    while ((getline l < file) > 0) print l
    close(file)
}

function esc(s) {
    gsub(/\\/, "\\e", s)
    gsub(/\342\200\224/, "\\(em", s)   # UTF-8 dashes, the docs' only non-ASCII
    gsub(/\342\200\223/, "\\(en", s)
    return s
}

# leading . or ' would be a request: protect them
function line_out(s) {
    if (s ~ /^[.']/) s = "\\&" s
    print s
}

# inline markup of an already escaped string
function inline(s,    out, i, j, t, u) {
    # [text](link) -> text
    out = ""
    while (match(s, /\[[^]]*\]\([^)]*\)/)) {
        t = substr(s, RSTART, RLENGTH)
        i = index(t, "](")
        u = substr(t, i + 2, length(t) - i - 2)
        t = substr(t, 2, i - 2)
        if (u ~ /^https?:/) t = t " (" u ")"
        out = out substr(s, 1, RSTART - 1) t
        s = substr(s, RSTART + RLENGTH)
    }
    s = out s
    # `code` -> bold
    out = ""
    while ((i = index(s, "`")) > 0) {
        j = index(substr(s, i + 1), "`")
        if (j == 0) break
        out = out substr(s, 1, i - 1) "\\fB" substr(s, i + 1, j - 1) "\\fR"
        s = substr(s, i + j + 1)
    }
    s = out s
    # **bold**
    out = ""
    while ((i = index(s, "**")) > 0) {
        j = index(substr(s, i + 2), "**")
        if (j == 0) break
        out = out substr(s, 1, i - 1) "\\fB" substr(s, i + 2, j - 1) "\\fR"
        s = substr(s, i + j + 3)
    }
    return out s
}

function cells(row, arr,    n, k) {
    gsub(/\\\|/, "\001", row)       # an escaped | inside a cell
    sub(/^[ \t]*\|/, "", row)
    sub(/\|[ \t]*$/, "", row)
    n = split(row, arr, "|")
    for (k = 1; k <= n; k++) {
        gsub(/\001/, "|", arr[k])
        sub(/^[ \t]+/, "", arr[k])
        sub(/[ \t]+$/, "", arr[k])
    }
    return n
}

function table_row(row,    n, k, c, body) {
    n = cells(row, c)
    if (row ~ /^[ \t]*\|[-: |]+\|[ \t]*$/) return   # the |---|---| line
    if (!in_table) {                                # the header row
        in_table = 1
        nhead = cells(row, head)
        return
    }
    print ".TP"
    line_out(inline(esc(c[1])))
    body = ""
    for (k = 2; k <= n; k++) {
        if (c[k] == "") continue
        if (body != "") body = body "; "
        body = body ((nhead > 2 && head[k] != "") ? head[k] ": " : "") c[k]
    }
    line_out(inline(esc(body)))
}

BEGIN {
    printf ".\\\" %s.%s: generated from the Markdown source by dist/man/md2man.awk\n", title, section
    print ".\\\" SPDX-License-Identifier: GPL-3.0-or-later"
    printf ".TH %s %s \"%s\" \"rheod %s\" \"rheod\"\n", toupper(title), section, date, version
    if (summary != "") {
        print ".SH NAME"
        printf "%s \\- %s\n", title, summary
    }
    if (headfile != "") copy(headfile)
    active = (from == "")
}

END {
    if (in_code) print ".fi\n.RE"
    if (tailfile != "") copy(tailfile)
}

{
    if (!active) {
        if ($0 == from) active = 1
        else next
    } else if (upto != "" && $0 == upto && !in_code) {
        exit
    }
}

# fenced code
/^```/ {
    if (!in_code) {
        in_code = 1; in_table = 0; in_list = 0
        print ".PP"; print ".RS 4"; print ".nf"
    } else {
        in_code = 0
        print ".fi"; print ".RE"
    }
    next
}
in_code { line_out(esc($0)); next }

/^# / { next }
/^## / {
    in_table = 0; in_list = 0
    t = substr($0, 4); gsub(/`/, "", t)
    print ".SH " toupper(esc(t))
    next
}
/^###+ / {
    in_table = 0; in_list = 0
    t = $0; sub(/^#+ /, "", t); gsub(/`/, "", t)
    print ".SS " esc(t)
    next
}
/^[ \t]*\|/ { table_row($0); next }
/^[ \t]*$/ {
    if (in_table || in_list) print ".PP"
    in_table = 0; in_list = 0
    para = 1
    next
}
/^[-*] / {
    in_table = 0; in_list = 1
    print ".IP \\(bu 2"
    line_out(inline(esc(substr($0, 3))))
    next
}
/^[0-9]+\. / {
    in_table = 0; in_list = 1
    t = $0; sub(/\. .*/, ".", t)
    print ".IP " t " 4"
    s = $0; sub(/^[0-9]+\. /, "", s)
    line_out(inline(esc(s)))
    next
}
{
    in_table = 0
    if (para && !in_list) print ".PP"
    para = 0
    s = $0
    sub(/^[ \t]+/, "", s)
    line_out(inline(esc(s)))
}
