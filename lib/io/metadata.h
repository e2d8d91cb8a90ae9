// Key=value metadata carried in the header of every vpgmm file (formats/README.md §Metadata).
// Order is kept and keys may repeat: "pg" lines form the provenance chain, oldest first,
// like SAM's @PG lines.
#pragma once
#include <initializer_list>
#include <optional>
#include <string>
#include <utility>
#include <vector>

namespace vp {

class Metadata {
public:
    using Entry = std::pair<std::string, std::string>;
    Metadata() = default;
    Metadata(std::initializer_list<Entry> entries) {
        for (const Entry &e : entries) add(e.first, e.second);
    }

    // Replace the first entry with this key (or append one).
    void set(const std::string &key, const std::string &value);
    // Append, keeping earlier entries with the same key.
    void add(const std::string &key, const std::string &value);
    std::optional<std::string> get(const std::string &key) const;
    std::vector<std::string> get_all(const std::string &key) const;
    void erase(const std::string &key);

    const std::vector<Entry> &entries() const { return entries_; }
    bool empty() const { return entries_.empty(); }

    // An image header's attribute, whose name need not be a vpgmm key (EXR's "owner",
    // "capDate"): kept for reading, refused by serialize().
    void add_foreign(const std::string &key, const std::string &value);
    // The values of every entry with this key, joined by newlines ("" if none).
    std::string joined(const std::string &key) const;

    // Provenance, like SAM's @PG lines: append_provenance_of copies an input's chain (lines
    // already present are kept once, so two inputs that share a history do not repeat it),
    // add_provenance appends this run's line "<tool>\t<version>\t<command line>" as
    // recorded by set_run_command(). Inputs first, then this run: the chain reads oldest first.
    void append_provenance_of(const Metadata &other);
    void add_provenance();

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

// This process's tool and command line, recorded once by the tool runner (cli/tool.h's
// run_tool) for every output's provenance.
void set_run_command(const std::string &tool, int argc, const char *const *argv);
const std::string &run_tool_name();
const std::string &run_command();

// The toolkit's version, recorded in provenance and printed by --version.
extern const char *const kVersion;

}  // namespace vp
