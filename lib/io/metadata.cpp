#include "io/metadata.h"

#include "util/error.h"

#include <algorithm>
#include <cctype>

namespace vp {

const char *const kVersion = "0.1.0";

bool Metadata::valid_key(const std::string &key) {
    if (key.empty() || key.size() > 64) return false;
    for (char c : key) {
        bool ok = (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') || c == '_' || c == '.' || c == '-';
        if (!ok) return false;
    }
    return true;
}

bool Metadata::valid_value(const std::string &value) {
    for (char c : value)
        if (c == '\n' || c == '\r' || c == '\0') return false;
    return true;
}

void Metadata::set(const std::string &key, const std::string &value) {
    for (auto &e : entries_)
        if (e.first == key) {
            e.second = value;
            return;
        }
    add(key, value);
}

namespace {
// Length of the well-formed UTF-8 sequence at s[i], 0 if there is none.
size_t utf8_sequence(const std::string &s, size_t i) {
    auto b = [&](size_t k) { return (unsigned char)s[k]; };
    unsigned char c = b(i);
    if (c < 0x80) return 1;
    size_t n = c >= 0xC2 && c <= 0xDF ? 2 : c >= 0xE0 && c <= 0xEF ? 3 : c >= 0xF0 && c <= 0xF4 ? 4 : 0;
    if (n == 0 || i + n > s.size()) return 0;
    for (size_t k = 1; k < n; ++k)
        if ((b(i + k) & 0xC0) != 0x80) return 0;
    unsigned char c1 = b(i + 1);
    if (c == 0xE0 && c1 < 0xA0) return 0;  // overlong
    if (c == 0xED && c1 > 0x9F) return 0;  // UTF-16 surrogates
    if (c == 0xF0 && c1 < 0x90) return 0;  // overlong
    if (c == 0xF4 && c1 > 0x8F) return 0;  // above U+10FFFF
    return n;
}
}  // namespace

bool Metadata::valid_utf8(const std::string &s) {
    for (size_t i = 0; i < s.size();) {
        size_t n = utf8_sequence(s, i);
        if (n == 0) return false;
        i += n;
    }
    return true;
}

void Metadata::add(const std::string &key, const std::string &value) {
    if (!valid_key(key)) fail("invalid metadata key '%s' (use a-z 0-9 _ . -)", key.c_str());
    // Values come from command lines and file names, which may be any bytes: a byte that is
    // not UTF-8 becomes U+FFFD, so that no writer makes a file the readers refuse.
    std::string v;
    for (size_t i = 0; i < value.size();) {
        size_t n = utf8_sequence(value, i);
        if (n == 0) {
            v += "\xEF\xBF\xBD";
            ++i;
            continue;
        }
        char c = value[i];
        if (c == '\n' || c == '\r' || c == '\0')
            v += ' ';
        else
            v.append(value, i, n);
        i += n;
    }
    entries_.emplace_back(key, v);
}

std::optional<std::string> Metadata::get(const std::string &key) const {
    for (const auto &e : entries_)
        if (e.first == key) return e.second;
    return std::nullopt;
}

std::vector<std::string> Metadata::get_all(const std::string &key) const {
    std::vector<std::string> out;
    for (const auto &e : entries_)
        if (e.first == key) out.push_back(e.second);
    return out;
}

void Metadata::erase(const std::string &key) {
    std::vector<Entry> kept;
    for (auto &e : entries_)
        if (e.first != key) kept.push_back(std::move(e));
    entries_ = std::move(kept);
}

std::string quote_command_line(int argc, const char *const *argv) {
    std::string out;
    for (int i = 0; i < argc; ++i) {
        std::string w = argv[i];
        bool plain = !w.empty();
        for (char c : w)
            if (!(isalnum(static_cast<unsigned char>(c)) ||
                  std::string("-_./=:,+@%").find(c) != std::string::npos))
                plain = false;
        if (i) out += ' ';
        if (plain) {
            out += w;
        } else {
            out += '\'';
            for (char c : w) out += (c == '\'') ? std::string("'\\''") : std::string(1, c);
            out += '\'';
        }
    }
    return out;
}

namespace {
std::string g_run_tool = "vpgmm", g_run_command;
}  // namespace

void set_run_command(const std::string &tool, int argc, const char *const *argv) {
    g_run_tool = tool;
    g_run_command = quote_command_line(argc, argv);
}
const std::string &run_tool_name() { return g_run_tool; }
const std::string &run_command() { return g_run_command; }

void Metadata::add_provenance() { add("pg", g_run_tool + "\t" + kVersion + "\t" + g_run_command); }

void Metadata::append_provenance_of(const Metadata &other) {
    const std::vector<std::string> have = get_all("pg");
    for (const auto &v : other.get_all("pg"))
        if (std::find(have.begin(), have.end(), v) == have.end()) add("pg", v);
}

void Metadata::add_foreign(const std::string &key, const std::string &value) {
    entries_.emplace_back(key, value);
}

std::string Metadata::joined(const std::string &key) const {
    std::string s;
    for (const auto &v : get_all(key)) s += (s.empty() ? "" : "\n") + v;
    return s;
}

std::string Metadata::serialize() const {
    std::string s;
    for (const auto &e : entries_) {
        if (!valid_key(e.first)) fail("invalid metadata key '%s' (use a-z 0-9 _ . -)", e.first.c_str());
        s += e.first + "=" + e.second + "\n";
    }
    return s;
}

Metadata Metadata::parse(const std::string &text, const std::string &what) {
    Metadata m;
    size_t pos = 0, line = 1;
    while (pos < text.size()) {
        size_t nl = text.find('\n', pos);
        if (nl == std::string::npos)
            fail("%s: metadata line %zu is not terminated by a newline", what.c_str(), line);
        std::string l = text.substr(pos, nl - pos);
        size_t eq = l.find('=');
        if (eq == std::string::npos) fail("%s: metadata line %zu has no '='", what.c_str(), line);
        std::string key = l.substr(0, eq), value = l.substr(eq + 1);
        if (!valid_key(key)) fail("%s: metadata line %zu: invalid key '%s'", what.c_str(), line, key.c_str());
        if (!valid_value(value) || value.find('\0') != std::string::npos)
            fail("%s: metadata line %zu: invalid characters in value", what.c_str(), line);
        if (!valid_utf8(value)) fail("%s: metadata line %zu: value is not valid UTF-8", what.c_str(), line);
        m.entries_.emplace_back(key, value);
        pos = nl + 1;
        ++line;
    }
    return m;
}

}  // namespace vp
