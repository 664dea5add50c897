# Sourced by the record scripts: splice DOC NAME TABLE replaces the lines between
# "<!-- NAME:begin -->" and "<!-- NAME:end -->" of the Markdown file DOC with the file TABLE, so
# that a page embeds its generated tables while its prose stays written by hand.
splice() {
  awk -v table="$3" -v name="$2" '
    $0 == "<!-- " name ":begin -->" { print; while ((getline line < table) > 0) print line; skip = 1; next }
    $0 == "<!-- " name ":end -->"   { skip = 0 }
    !skip' "$1" > "$1.new"
  mv "$1.new" "$1"
}
