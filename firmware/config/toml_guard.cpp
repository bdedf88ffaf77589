#include "firmware/config/toml_guard.hpp"

#include <cstddef>

namespace rigidlift::firmware {

namespace {

class Scanner {
  public:
    explicit Scanner(std::string_view text) : text_(text) {}

    TomlTextProblem run() noexcept {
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

    // From the '[' of a header to its first ']' outside quotes, on one line.
    bool header() noexcept {
        const std::size_t open = i_;
        ++i_;
        while (i_ < text_.size()) {
            const char c = text_[i_];
            if (c == '\n') break;
            if (c == ']') {
                ++i_;
                if (i_ < text_.size() && text_[i_] == ']') ++i_;  // "[[...]]"
                return true;
            }
            if (c == '"' || c == '\'') {
                // A quoted key part ends on its line: stop at the newline either way.
                const char quote = c;
                ++i_;
                while (i_ < text_.size() && text_[i_] != quote && text_[i_] != '\n') {
                    if (quote == '"' && text_[i_] == '\\' && i_ + 1 < text_.size() &&
                        text_[i_ + 1] != '\n')
                        ++i_;
                    ++i_;
                }
                if (i_ < text_.size() && text_[i_] == quote) ++i_;
                continue;
            }
            ++i_;
        }
        problem_ = {true, line_, static_cast<int>(open - line_begin_) + 1};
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

TomlTextProblem findUnclosedTableHeader(std::string_view text) noexcept {
    return Scanner(text).run();
}

}  // namespace rigidlift::firmware
