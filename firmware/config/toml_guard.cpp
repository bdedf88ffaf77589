#include "firmware/config/toml_guard.hpp"

#include <cstddef>

namespace rigidlift::firmware {

namespace {

class Scanner {
  public:
    explicit Scanner(std::string_view text) : text_(text) {}

    TomlTextProblem run() noexcept {
        // Bytes first: nothing but printable ASCII, tab, CR and LF anywhere.
        int line = 1;
        std::size_t begin = 0;
        for (std::size_t k = 0; k < text_.size(); ++k) {
            const auto b = static_cast<unsigned char>(text_[k]);
            if (b == '\n') {
                ++line;
                begin = k + 1;
            } else if (!(b == '\t' || b == '\r' || (b >= 0x20 && b <= 0x7E))) {
                return {true, line, static_cast<int>(k - begin) + 1,
                        "a byte that is not printable ASCII (team and scenario files are ASCII)"};
            }
        }
        bool line_start = true;  // only whitespace so far on this line, outside any value
        while (i_ < text_.size()) {
            const char c = text_[i_];
            if (c == '\n') {
                newline();
                line_start = depth_ == 0;
                continue;
            }
            if (c == ' ' || c == '\t' || c == '\r') {
                ++i_;
                continue;
            }
            if (line_start && depth_ == 0 && c == '[') {
                if (!header()) return problem_;
                line_start = false;
                continue;
            }
            line_start = false;
            if (c == '#') {
                while (i_ < text_.size() && text_[i_] != '\n') ++i_;
            } else if (c == '"' || c == '\'') {
                string(c);
            } else if (c == '[') {
                ++depth_;
                ++i_;
            } else if (c == ']') {
                if (depth_ > 0) --depth_;
                ++i_;
            } else if (c == '{' || c == '}') {
                problem_ = {true, line_, static_cast<int>(i_ - line_begin_) + 1,
                            "an inline table's brace (no file of the project uses inline tables)"};
                return problem_;
            } else {
                ++i_;
            }
        }
        return problem_;
    }

  private:
    void newline() noexcept {
        ++i_;
        ++line_;
        line_begin_ = i_;
    }

    static bool bareKeyChar(char c) noexcept {
        return (c >= 'A' && c <= 'Z') || (c >= 'a' && c <= 'z') || (c >= '0' && c <= '9') ||
               c == '_' || c == '-';
    }
    void skipBlanks() noexcept {
        while (i_ < text_.size() && (text_[i_] == ' ' || text_[i_] == '\t')) ++i_;
    }
    // One key part: bare characters, or a one-line quoted string.
    bool keyPart() noexcept {
        if (i_ >= text_.size()) return false;
        const char c = text_[i_];
        if (bareKeyChar(c)) {
            while (i_ < text_.size() && bareKeyChar(text_[i_])) ++i_;
            return true;
        }
        if (c != '"' && c != '\'') return false;
        ++i_;
        while (i_ < text_.size() && text_[i_] != c) {
            if (text_[i_] == '\n') return false;
            if (c == '"' && text_[i_] == '\\') {
                ++i_;
                if (i_ >= text_.size() || text_[i_] == '\n') return false;
            }
            ++i_;
        }
        if (i_ >= text_.size()) return false;
        ++i_;
        return true;
    }

    // A whole table header as TOML defines it, on one line:
    // "[" or "[[", blanks, key ( blanks "." blanks key )*, blanks, "]" or "]]".
    bool header() noexcept {
        const std::size_t open = i_;
        ++i_;
        const bool array = i_ < text_.size() && text_[i_] == '[';
        if (array) ++i_;
        bool ok = true;
        skipBlanks();
        ok = keyPart();
        while (ok) {
            skipBlanks();
            if (i_ < text_.size() && text_[i_] == '.') {
                ++i_;
                skipBlanks();
                ok = keyPart();
                continue;
            }
            break;
        }
        if (ok) ok = i_ < text_.size() && text_[i_] == ']';
        if (ok) {
            ++i_;
            if (array) {
                ok = i_ < text_.size() && text_[i_] == ']';
                if (ok) ++i_;
            }
        }
        if (ok) return true;
        problem_ = {true, line_, static_cast<int>(open - line_begin_) + 1,
                    "a malformed table header (a header is one line: [name] or [[name]], "
                    "names bare or quoted, joined by dots)"};
        return false;
    }

    // A basic ("), literal ('), or multi-line (""" or ''') string, from its
    // opening quote to past its closing one (or the end of the text).
    void string(char quote) noexcept {
        const bool multi =
            i_ + 2 < text_.size() && text_[i_ + 1] == quote && text_[i_ + 2] == quote;
        i_ += multi ? 3 : 1;
        while (i_ < text_.size()) {
            const char c = text_[i_];
            if (c == '\n') {
                if (!multi) return;  // an unterminated string: toml++ reports it
                newline();
                continue;
            }
            if (quote == '"' && c == '\\') {
                i_ += 2;
                continue;
            }
            if (c == quote) {
                if (!multi) {
                    ++i_;
                    return;
                }
                if (i_ + 2 < text_.size() && text_[i_ + 1] == quote && text_[i_ + 2] == quote) {
                    i_ += 3;
                    // Up to two more quotes belong to the string's content.
                    while (i_ < text_.size() && text_[i_] == quote) ++i_;
                    return;
                }
            }
            ++i_;
        }
    }

    std::string_view text_;
    std::size_t i_ = 0;
    std::size_t line_begin_ = 0;
    int line_ = 1;
    int depth_ = 0;  // open '[' of array values
    TomlTextProblem problem_{};
};

}  // namespace

TomlTextProblem findMalformedTableHeader(std::string_view text) noexcept {
    return Scanner(text).run();
}

}  // namespace rigidlift::firmware
