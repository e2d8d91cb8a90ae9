// Key=value metadata carried in the header of every vpgmm file (formats/README.md §Metadata).
// Order is kept and keys may repeat: "pg" lines form the provenance chain, oldest first,
// like SAM's @PG lines.
#pragma once
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vp {

class Metadata {
public:
    using Entry = std::pair<std::string, std::string>;

    // Replace the first entry with this key (or append one).
    void set(const std::string &key, const std::string &value);
    // Append, keeping earlier entries with the same key.
    void add(const std::string &key, const std::string &value);
    std::optional<std::string> get(const std::string &key) const;
    std::vector<std::string> get_all(const std::string &key) const;
    void erase(const std::string &key);

    const std::vector<Entry> &entries() const { return entries_; }
    bool empty() const { return entries_.empty(); }

    // Append a provenance line: "<tool>\t<version>\t<command line>". Earlier "pg" lines of
    // the input are expected to have been copied in first, so the chain reads oldest first.
    void add_provenance(const std::string &tool, int argc, const char *const *argv);
    // Copy the provenance chain of another file (its "pg" entries) to the end of this one.
    void append_provenance_of(const Metadata &other);

    // "key=value\n" lines, UTF-8, no NUL.
    std::string serialize() const;
    // Strict parse; throws Error naming `what` (e.g. the file) on bad syntax.
    static Metadata parse(const std::string &text, const std::string &what);

    static bool valid_key(const std::string &key);
    static bool valid_value(const std::string &value);
    // Well-formed UTF-8 (no overlong forms, surrogates or code points above U+10FFFF), as
    // formats/README.md requires of metadata text.
    static bool valid_utf8(const std::string &s);

private:
    std::vector<Entry> entries_;
};

// Command-line words joined with shell quoting where needed, for provenance.
std::string quote_command_line(int argc, const char *const *argv);

// The toolkit's version, recorded in provenance and printed by --version.
extern const char *const kVersion;

}  // namespace vp
