#include "firmware/config/team_key.hpp"

#include <fcntl.h>
#include <sodium.h>
#include <sys/stat.h>
#include <unistd.h>

#include <cerrno>
#include <cstdio>
#include <cstring>
#include <stdexcept>

#include "firmware/config/config_error.hpp"

namespace rigidlift::firmware {
namespace {

// Longer than any valid file (tag, space, 64 digits, newline: 87 bytes), so
// that a longer one is seen to be longer without reading it all.
constexpr std::size_t kReadLimit = 256;

[[noreturn]] void refuse(const std::string& path, const std::string& reason) {
    throw ConfigError(path, "", reason);
}

std::string octalMode(mode_t mode) {
    char text[8];
    std::snprintf(text, sizeof text, "%04o", static_cast<unsigned>(mode & 07777));
    return text;
}

void initSodium() {
    // Idempotent and thread-safe; fails only when the library cannot set
    // itself up (no randomness source).
    if (::sodium_init() < 0) throw std::runtime_error("libsodium: sodium_init failed");
}

int hexValue(char c) {
    if (c >= '0' && c <= '9') return c - '0';
    if (c >= 'a' && c <= 'f') return c - 'a' + 10;
    return -1;
}

bool isZero(const link::TeamKey& key) {
    for (std::uint8_t b : key)
        if (b != 0) return false;
    return true;
}

class Fd {
  public:
    explicit Fd(int fd) : fd_(fd) {}
    Fd(const Fd&) = delete;
    Fd& operator=(const Fd&) = delete;
    ~Fd() {
        if (fd_ >= 0) ::close(fd_);
    }
    int get() const { return fd_; }
    // close(2)'s own result (an NFS or quota error can surface here).
    bool close() {
        const int fd = fd_;
        fd_ = -1;
        return ::close(fd) == 0;
    }

  private:
    int fd_;
};

std::string directoryOf(const std::string& path) {
    const auto slash = path.rfind('/');
    if (slash == std::string::npos) return ".";
    if (slash == 0) return "/";
    return path.substr(0, slash);
}

const std::string kFormatHint = std::string("expected one line \"") + kTeamKeyTag +
                                " <64 lowercase hex digits>\" (as rigidlift-keygen writes it)";

}  // namespace

std::string formatTeamKey(const link::TeamKey& key) {
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string text = std::string(kTeamKeyTag) + " ";
    for (std::uint8_t b : key) {
        text += kDigits[b >> 4];
        text += kDigits[b & 0x0F];
    }
    return text + "\n";
}

link::TeamKey readTeamKeyFile(const std::string& path) {
    // O_NOFOLLOW: the key is the file itself, never where a link points (a
    // link in a directory someone else can write could be turned to another
    // file). O_NONBLOCK: a FIFO put in its place must not hang the boot.
    Fd fd(::open(path.c_str(), O_RDONLY | O_NOFOLLOW | O_NONBLOCK | O_CLOEXEC | O_NOCTTY));
    if (fd.get() < 0) {
        const int e = errno;
        if (e == ENOENT) {
            refuse(path,
                   "no team key file: generate the team's key once with `rigidlift-keygen PATH` "
                   "and install it on every vehicle and the ground station (scripts/flash --key; "
                   "docs/service.md, \"The team key\")");
        }
        if (e == ELOOP) {
            refuse(path,
                   "is a symbolic link: the team key file must be a regular file itself, not a "
                   "link to one");
        }
        if (e == EACCES) {
            refuse(path, std::string("cannot be opened: ") + std::strerror(e) +
                             " (the key is readable by its owner and, at most, its group)");
        }
        refuse(path, std::string("cannot be opened: ") + std::strerror(e));
    }
    struct stat st {};
    if (::fstat(fd.get(), &st) != 0) refuse(path, std::string("fstat: ") + std::strerror(errno));
    if (!S_ISREG(st.st_mode)) {
        refuse(path, std::string("is not a regular file (") +
                         (S_ISDIR(st.st_mode) ? "a directory" : "a device, FIFO or socket") + ")");
    }
    const std::string mode = octalMode(st.st_mode);
    if ((st.st_mode & (S_IROTH | S_IWOTH)) != 0) {
        refuse(path, "mode " + mode + " lets every user " +
                         ((st.st_mode & S_IROTH) != 0 ? "read" : "write") +
                         " the team key: refused (chmod 600, or 640 for a group; then consider "
                         "the key seen and make a new one for the whole team if others could "
                         "log in)");
    }
    if ((st.st_mode & S_IWGRP) != 0) {
        refuse(path, "mode " + mode +
                         " lets the file's group replace the team key: refused (chmod 600, or "
                         "640 for a group)");
    }
    char buffer[kReadLimit];
    std::size_t size = 0;
    while (size < sizeof buffer) {
        const ssize_t n = ::read(fd.get(), buffer + size, sizeof buffer - size);
        if (n < 0) {
            if (errno == EINTR) continue;
            refuse(path, std::string("read: ") + std::strerror(errno));
        }
        if (n == 0) break;
        size += static_cast<std::size_t>(n);
    }
    if (size == sizeof buffer) {
        sodium_memzero(buffer, sizeof buffer);
        refuse(path, "is longer than " + std::to_string(kReadLimit) + " bytes: " + kFormatHint);
    }
    std::string text(buffer, size);
    sodium_memzero(buffer, sizeof buffer);
    const std::string tag = std::string(kTeamKeyTag) + " ";
    if (text.compare(0, tag.size(), tag) != 0) {
        sodium_memzero(text.data(), text.size());
        refuse(path,
               (size == 0 ? "is empty: " : "does not start with \"" + tag + "\": ") + kFormatHint);
    }
    std::string digits = text.substr(tag.size());
    sodium_memzero(text.data(), text.size());
    if (!digits.empty() && digits.back() == '\n') digits.pop_back();
    const auto wipe = [&] { sodium_memzero(digits.data(), digits.size()); };
    if (digits.find('\r') != std::string::npos) {
        wipe();
        refuse(path, "has a carriage return (DOS line ends): " + kFormatHint);
    }
    if (digits.size() != 2 * link::kTeamKeyBytes) {
        const std::size_t got = digits.size();
        wipe();
        refuse(path, "the key has " + std::to_string(got) + " characters, not " +
                         std::to_string(2 * link::kTeamKeyBytes) + " (a " +
                         std::to_string(link::kTeamKeyBytes) + "-byte key): " + kFormatHint);
    }
    link::TeamKey key{};
    for (std::size_t i = 0; i < key.size(); ++i) {
        const int hi = hexValue(digits[2 * i]);
        const int lo = hexValue(digits[2 * i + 1]);
        if (hi < 0 || lo < 0) {
            wipe();
            sodium_memzero(key.data(), key.size());
            refuse(path, "character " + std::to_string(tag.size() + 2 * i + (hi < 0 ? 1 : 2)) +
                             " of the line is not a lowercase hex digit: " + kFormatHint);
        }
        key[i] = static_cast<std::uint8_t>(hi << 4 | lo);
    }
    wipe();
    if (isZero(key)) {
        refuse(path, "the key is all zeros: a placeholder, not a generated key (rigidlift-keygen)");
    }
    return key;
}

void writeNewTeamKeyFile(const std::string& path, const link::TeamKey& key) {
    if (isZero(key)) refuse(path, "refusing to write the all-zero key");
    Fd fd(::open(path.c_str(), O_CREAT | O_EXCL | O_WRONLY | O_NOFOLLOW | O_CLOEXEC, 0600));
    if (fd.get() < 0) {
        const int e = errno;
        if (e == EEXIST) {
            refuse(path,
                   "already exists: refusing to overwrite a team key (every vehicle and the "
                   "ground station holding it would stop hearing a team with a new one); "
                   "remove it first if a new key for the whole team is what you want");
        }
        refuse(path, std::string("cannot be created: ") + std::strerror(e));
    }
    // The file is ours from here: any failure removes it, so that a retry
    // does not meet a half-written key it refuses to overwrite.
    const auto fail = [&](const std::string& what) {
        const std::string reason = what + ": " + std::strerror(errno);
        ::unlink(path.c_str());
        refuse(path, reason);
    };
    // open's mode is masked by the umask; 0600 exactly whatever it is.
    if (::fchmod(fd.get(), 0600) != 0) fail("fchmod");
    std::string text = formatTeamKey(key);
    std::size_t written = 0;
    while (written < text.size()) {
        const ssize_t n = ::write(fd.get(), text.data() + written, text.size() - written);
        if (n < 0) {
            if (errno == EINTR) continue;
            sodium_memzero(text.data(), text.size());
            fail("write");
        }
        written += static_cast<std::size_t>(n);
    }
    sodium_memzero(text.data(), text.size());
    if (::fsync(fd.get()) != 0) fail("fsync");
    if (!fd.close()) fail("close");
    // The new directory entry is durable only once the directory is synced.
    const std::string dir = directoryOf(path);
    Fd dfd(::open(dir.c_str(), O_RDONLY | O_DIRECTORY | O_CLOEXEC));
    if (dfd.get() < 0 || ::fsync(dfd.get()) != 0) fail("fsync of the directory " + dir);
}

link::TeamKey randomTeamKey() {
    initSodium();
    link::TeamKey key{};
    do {
        ::randombytes_buf(key.data(), key.size());
    } while (isZero(key));  // probability 2^-256: the check is for the contract
    return key;
}

std::uint64_t randomSessionNonce() {
    initSodium();
    std::uint64_t nonce = 0;
    while (nonce == 0) ::randombytes_buf(&nonce, sizeof nonce);
    return nonce;
}

std::string teamKeyFingerprint(const link::TeamKey& key) {
    initSodium();
    static constexpr char kPrefix[] = "rigidlift team key fingerprint";
    crypto_generichash_state state;
    std::uint8_t hash[32];
    crypto_generichash_init(&state, nullptr, 0, sizeof hash);
    crypto_generichash_update(&state, reinterpret_cast<const unsigned char*>(kPrefix),
                              sizeof kPrefix - 1);
    crypto_generichash_update(&state, key.data(), key.size());
    crypto_generichash_final(&state, hash, sizeof hash);
    static constexpr char kDigits[] = "0123456789abcdef";
    std::string text;
    for (int i = 0; i < 8; ++i) {
        text += kDigits[hash[i] >> 4];
        text += kDigits[hash[i] & 0x0F];
    }
    return text;
}

link::Credentials loadCredentials(const std::string& key_path) {
    link::Credentials c;
    c.key = readTeamKeyFile(key_path);
    c.session = randomSessionNonce();
    return c;
}

}  // namespace rigidlift::firmware
