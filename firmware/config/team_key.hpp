// The team key as a file, and the random values the composers draw at boot
// (issue 15, "Keys"; the MAC that uses them is PROTOCOL.md's "Authentication").
//
// The file is one line of text:
//
//     rigidlift-team-key-v1 <64 lowercase hex digits>\n
//
// Text rather than 32 raw bytes: it can be copied and pasted between hosts
// (an ssh session, a password manager), two copies can be compared with diff
// or cmp, and a truncated or mangled copy is detected here (the tag, the
// length, the digits) instead of becoming a different key. The tag names the
// format's version, so a later format is refused rather than misread.
//
// rigidlift-keygen writes it (mode 0600, never over an existing file);
// rigidlift-fw and rigidlift-gcs read it at boot from the team file's
// `network.key_file` (default kDefaultTeamKeyPath) or `--key-file`, and refuse
// to start when it is refused here. docs/service.md, "The team key".
#pragma once

#include <cstdint>
#include <string>

#include "firmware/link_credentials.hpp"

namespace rigidlift::firmware {

inline constexpr const char* kDefaultTeamKeyPath = "/etc/rigidlift/team.key";
inline constexpr const char* kTeamKeyTag = "rigidlift-team-key-v1";

// The key in `path`. Throws ConfigError naming the path and the reason when
// the file is missing, a symbolic link, not a regular file, writable by its
// group or by anyone, readable by anyone (mode o+r: the key would be every
// local user's), not exactly the one line above, or the all-zero key (never
// one rigidlift-keygen draws: a file of zeros is a placeholder, not a key).
// Group-readable (0640) is accepted: a root-owned key shared with the
// service's group.
link::TeamKey readTeamKeyFile(const std::string& path);

// Creates `path` holding `key`: O_CREAT | O_EXCL | O_NOFOLLOW (never over an
// existing file or through a link), mode 0600 whatever the umask (fchmod),
// then fsync of the file and of its directory so that a power cut after
// success cannot lose it. Throws ConfigError when the file exists or any
// step fails (a partly written file is removed).
void writeNewTeamKeyFile(const std::string& path, const link::TeamKey& key);

// The file's text for `key` (the line above, with its newline).
std::string formatTeamKey(const link::TeamKey& key);

// 32 bytes from libsodium's randombytes_buf (the kernel's CSPRNG); never the
// all-zero key. Throws std::runtime_error if libsodium cannot initialise.
link::TeamKey randomTeamKey();

// A session nonce for this boot (link::Credentials::session): random, never 0.
std::uint64_t randomSessionNonce();

// What an operator compares between hosts without showing the key: the first
// 8 bytes of BLAKE2b-256("rigidlift team key fingerprint" || key), 16 lowercase
// hex digits. The prefix keeps it apart from every key derived from the team
// key for the MAC.
std::string teamKeyFingerprint(const link::TeamKey& key);

// A key and this boot's session nonce: what rigidlift-fw and rigidlift-gcs
// put into their roles at boot.
link::Credentials loadCredentials(const std::string& key_path);

}  // namespace rigidlift::firmware
