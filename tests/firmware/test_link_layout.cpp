// The link protocol's tables against firmware/PROTOCOL.md, read at test time:
// every row of the document (name, offset, type, size, range) equals the
// code's table (link_layout.hpp), so the two cannot drift; then round trips
// and every range violation, built byte by byte from the DOCUMENT's rows (not
// from the encoder's output): a message written from the spec decodes to the
// values written, encodes back to the same bytes, and each rule of the Range
// column rejects exactly its violations with the row's offset.
#include <algorithm>
#include <bit>
#include <cmath>
#include <cstdint>
#include <fstream>
#include <limits>
#include <map>
#include <optional>
#include <regex>
#include <sstream>
#include <string>
#include <vector>

#include "firmware/crc32c.hpp"
#include "firmware/link_layout.hpp"
#include "firmware/link_protocol.hpp"

#include "link_test_auth.hpp"
#include "test_data.hpp"

#include <sodium.h>

#include <CppUTest/TestHarness.h>

using namespace rigidlift::firmware::link;
namespace layout = rigidlift::firmware::link::layout;

namespace {

using Bytes = std::vector<std::uint8_t>;

// ---- PROTOCOL.md, parsed ----

struct DocRow {
    std::string name;
    std::size_t offset = 0;
    std::string type;
    std::size_t size = 0;
    std::string range;
};

struct DocTable {
    std::string heading;
    std::optional<int> type_code;     // "(type N, ..."
    std::optional<std::size_t> size;  // "..., N bytes)"
    std::vector<DocRow> rows;
};

std::string trim(const std::string& s) {
    const auto b = s.find_first_not_of(" \t");
    const auto e = s.find_last_not_of(" \t");
    return b == std::string::npos ? "" : s.substr(b, e - b + 1);
}

std::vector<std::string> cells(const std::string& line) {
    std::vector<std::string> out;
    std::stringstream in(line.substr(1));
    std::string cell;
    while (std::getline(in, cell, '|')) out.push_back(trim(cell));
    return out;
}

// Tables whose header row reads "| Field | Offset | Type | Size | Range |",
// keyed by the first word of the heading above them.
std::map<std::string, DocTable> readProtocolMd() {
    std::ifstream in(rigidlift::test::testDataPath("firmware/PROTOCOL.md"));
    CHECK_TEXT(in.good(), "firmware/PROTOCOL.md not readable");
    std::map<std::string, DocTable> tables;
    std::string line, heading;
    DocTable* current = nullptr;
    bool in_rows = false;
    while (std::getline(in, line)) {
        if (line.rfind('#', 0) == 0) {
            heading = trim(line.substr(line.find_first_not_of('#')));
            current = nullptr;
            in_rows = false;
            continue;
        }
        if (line.rfind('|', 0) != 0) {
            in_rows = false;
            continue;
        }
        const std::vector<std::string> c = cells(line);
        if (!in_rows && current == nullptr && c.size() >= 5 && c[0] == "Field" &&
            c[1] == "Offset" && c[2] == "Type" && c[3] == "Size" && c[4] == "Range") {
            const std::string key = heading.substr(0, heading.find(' '));
            current = &tables[key];
            current->heading = heading;
            std::smatch m;
            if (std::regex_search(heading, m, std::regex(R"(\(type (\d+),)")))
                current->type_code = std::stoi(m[1]);
            if (std::regex_search(heading, m, std::regex(R"((\d+) bytes\))")))
                current->size = std::stoul(m[1]);
            in_rows = true;
            continue;
        }
        if (!in_rows || c.size() < 5 || c[0].rfind("---", 0) == 0 ||
            c[0].find_first_not_of("-:") == std::string::npos)
            continue;
        current->rows.push_back({c[0], std::stoul(c[1]), c[2], std::stoul(c[3]), c[4]});
    }
    return tables;
}

// The current test's reading of the document (TEST_GROUP setup and
// teardown, so that CppUTest's leak check sees it freed).
std::map<std::string, DocTable>* g_doc = nullptr;

const std::map<std::string, DocTable>& doc() {
    return *g_doc;
}

const DocTable& docTable(const std::string& name) {
    const auto it = doc().find(name);
    CHECK_TEXT(it != doc().end(), ("PROTOCOL.md has no table for " + name).c_str());
    return it->second;
}

// "version 3" in the document's title.
int docVersion() {
    std::ifstream in(rigidlift::test::testDataPath("firmware/PROTOCOL.md"));
    std::string title;
    std::getline(in, title);
    std::smatch m;
    CHECK(std::regex_search(title, m, std::regex(R"(version (\d+))")));
    return std::stoi(m[1]);
}

// ---- The Range column, as PROTOCOL.md's "Wire types" section defines it ----

bool isInteger(const std::string& t) {
    return t == "u8" || t == "u16" || t == "u32" || t == "u64" || t == "i64" || t == "bool" ||
           t == "mode";
}
bool isFloat(const std::string& t) {
    return t == "f32" || t == "f64" || t == "vec3" || t == "vec4";
}

std::int64_t docTypeMin(const std::string& t) {
    return t == "i64" ? std::numeric_limits<std::int64_t>::min() : 0;
}
std::int64_t docTypeMax(const std::string& t) {
    if (t == "u16") return 0xFFFF;
    if (t == "u32") return 0xFFFFFFFF;
    if (t == "u64" || t == "i64") return std::numeric_limits<std::int64_t>::max();
    return 0xFF;
}

struct DocRange {
    std::int64_t lo = 0, hi = 0;  // integer rows: inclusive
};

// "-", "a..b" or ">= a" (integers; "-" is the type's own range).
DocRange integerRange(const DocRow& r) {
    std::smatch m;
    if (r.range == "-") return {docTypeMin(r.type), docTypeMax(r.type)};
    if (std::regex_match(r.range, m, std::regex(R"((-?\d+)\.\.(-?\d+))")))
        return {std::stoll(m[1]), std::stoll(m[2])};
    if (std::regex_match(r.range, m, std::regex(R"(>= (-?\d+))")))
        return {std::stoll(m[1]), docTypeMax(r.type)};
    FAIL(("unreadable range \"" + r.range + "\" of " + r.name).c_str());
    return {};
}

// A number row's Range: "finite" alone, "> a" (finite, above a) or "a..b"
// (finite, inclusive); a and b decimal.
struct DocRealRange {
    bool ranged = false;
    double lo = 0, hi = 0;
    bool lo_open = false;
};
DocRealRange realRange(const DocRow& r) {
    std::smatch m;
    if (r.range == "finite") return {};
    const std::string number = R"((-?\d+(?:\.\d+)?))";
    if (std::regex_match(r.range, m, std::regex("> " + number)))
        return {true, std::stod(m[1]), std::numeric_limits<double>::infinity(), true};
    if (std::regex_match(r.range, m, std::regex(number + R"(\.\.)" + number)))
        return {true, std::stod(m[1]), std::stod(m[2]), false};
    FAIL(("unreadable number range \"" + r.range + "\" of " + r.name).c_str());
    return {};
}

// A valid value of a number row, varied with its offset where the range allows.
double validNumber(const DocRow& r, std::size_t at) {
    const DocRealRange range = realRange(r);
    const double pattern = static_cast<double>(at) + 0.25;
    if (!range.ranged) return pattern;
    if (std::isinf(range.hi)) return range.lo + pattern;
    return range.lo + (range.hi - range.lo) * (static_cast<double>(at % 7) + 1.0) / 9.0;
}

int flagBit(const DocRow& r) {
    std::smatch m;
    CHECK_TEXT(std::regex_match(r.range, m, std::regex(R"(bit ([0-7]))")), r.name.c_str());
    return std::stoi(m[1]);
}

// ---- Code table vs document table ----

template <class T>
void checkAgainstDoc() {
    const std::string name(layout::Layout<T>::kName);
    const DocTable& d = docTable(name);
    constexpr auto rows = layout::specs<T>();
    CHECK_EQUAL_TEXT(rows.size(), d.rows.size(), (name + ": row count").c_str());
    for (std::size_t k = 0; k < std::min(rows.size(), d.rows.size()); ++k) {
        const layout::FieldSpec& c = rows[k];
        const DocRow& r = d.rows[k];
        const std::string what = name + " row " + std::to_string(k) + " (" + r.name + ")";
        STRCMP_EQUAL_TEXT(std::string(c.name).c_str(), r.name.c_str(), what.c_str());
        CHECK_EQUAL_TEXT(c.offset, r.offset, what.c_str());
        STRCMP_EQUAL_TEXT(std::string(layout::wireTypeName(c.type)).c_str(), r.type.c_str(),
                          what.c_str());
        CHECK_EQUAL_TEXT(c.size, r.size, what.c_str());
        if (isInteger(r.type)) {
            const DocRange want = integerRange(r);
            const std::int64_t lo = c.ranged ? c.min : layout::typeMin(c.type);
            const std::int64_t hi = c.ranged ? c.max : layout::typeMax(c.type);
            CHECK_EQUAL_TEXT(want.lo, lo, (what + ": range min").c_str());
            CHECK_EQUAL_TEXT(want.hi, hi, (what + ": range max").c_str());
        } else if (isFloat(r.type)) {
            const DocRealRange want = realRange(r);
            CHECK_EQUAL_TEXT(want.ranged, c.real_ranged, (what + ": ranged").c_str());
            if (want.ranged && c.real_ranged) {
                DOUBLES_EQUAL_TEXT(want.lo, c.real.min, 0.0, (what + ": range min").c_str());
                CHECK_TEXT(want.hi == c.real.max, (what + ": range max").c_str());
                CHECK_EQUAL_TEXT(want.lo_open, c.real.min_open, (what + ": open min").c_str());
            }
        } else if (r.type == "chars") {
            STRCMP_EQUAL_TEXT("ascii", r.range.c_str(), what.c_str());
        } else if (r.type == "flags") {
            CHECK_EQUAL_TEXT(1u << flagBit(r), c.bit, what.c_str());
        } else if (r.type == "zeros") {
            STRCMP_EQUAL_TEXT("0", r.range.c_str(), what.c_str());
        } else if (r.type == "slots") {
            STRCMP_EQUAL_TEXT(std::string(c.count_field).c_str(), r.range.c_str(), what.c_str());
        }
    }
    if (d.size) CHECK_EQUAL_TEXT(*d.size, layout::kSize<T>, (name + ": size").c_str());
}

template <class T>
void checkMessageAgainstDoc() {
    checkAgainstDoc<T>();
    const DocTable& d = docTable(std::string(layout::Layout<T>::kName));
    CHECK_TEXT(d.type_code.has_value(), d.heading.c_str());
    CHECK_EQUAL_TEXT(*d.type_code, static_cast<int>(layout::kTypeOf<T>), d.heading.c_str());
    CHECK_EQUAL(d.size.value_or(0), payloadSize(layout::kTypeOf<T>));
}

// ---- Messages written from the document ----

// A row of a table placed at its payload offset, named with its slot prefix.
struct Placed {
    const DocRow& row;
    std::size_t at;
    std::string name;
};

std::vector<Placed> placed(const DocTable& table, std::size_t base, const std::string& prefix) {
    std::vector<Placed> out;
    for (const DocRow& r : table.rows) out.push_back({r, base + r.offset, prefix + r.name});
    return out;
}

// The value written for a row: raw bits (integers as two's complement, f64
// and f32 fields as the double they decode to), so comparisons are exact.
using Expected = std::map<std::string, std::vector<std::uint64_t>>;

void put(Bytes& b, std::size_t at, std::uint64_t v, std::size_t size) {
    for (std::size_t k = 0; k < size; ++k) b[at + k] = static_cast<std::uint8_t>(v >> (8 * k));
}

std::uint64_t doubleBits(double v) {
    return std::bit_cast<std::uint64_t>(v);
}

// A valid value for every row of `table` at payload offset `base`: ranged
// integers about the middle of their range, the others a pattern of the offset
// (so a field read from the wrong place shows), even flag bits set and odd
// ones clear, reserved bytes 0, and the used slots written from their table.
void writeFromDoc(const DocTable& table, Bytes& b, std::size_t base, const std::string& prefix,
                  Expected& expected) {
    std::map<std::string, std::int64_t> written;
    for (const auto& [r, at, key] : placed(table, base, prefix)) {
        if (isInteger(r.type)) {
            const DocRange range = integerRange(r);
            std::int64_t v = 0;
            if (r.range == "-") {
                std::uint64_t raw = 0;  // top bit clear: an i64 pattern stays positive
                for (std::size_t k = 0; k < r.size; ++k)
                    raw |= static_cast<std::uint64_t>((at * 13 + k * 31 + 17) & 0x7F) << (8 * k);
                v = static_cast<std::int64_t>(raw);
            } else {
                v = std::clamp(range.lo / 2 + range.hi / 2 + 1, range.lo, range.hi);
            }
            put(b, at, static_cast<std::uint64_t>(v), r.size);
            written[r.name] = v;
            expected[key] = {static_cast<std::uint64_t>(v)};
        } else if (r.type == "f64" || r.type == "vec3" || r.type == "vec4") {
            std::vector<std::uint64_t> bits;
            for (std::size_t k = 0; k < r.size / 8; ++k) {
                const double v = validNumber(r, at + 8 * k);
                put(b, at + 8 * k, doubleBits(v), 8);
                bits.push_back(doubleBits(v));
            }
            expected[key] = bits;
        } else if (r.type == "f32") {
            const float v = static_cast<float>(validNumber(r, at) + 0.25);
            put(b, at, std::bit_cast<std::uint32_t>(v), 4);
            expected[key] = {doubleBits(static_cast<double>(v))};
        } else if (r.type == "flags") {
            const int bit = flagBit(r);
            if (bit % 2 == 0) b[at] |= static_cast<std::uint8_t>(1u << bit);
            expected[key] = {bit % 2 == 0 ? 1u : 0u};
        } else if (r.type == "zeros") {
            put(b, at, 0, r.size);
        } else if (r.type == "chars") {
            // Printable text over part of the field (varied with the offset), then NULs.
            std::vector<std::uint64_t> bytes(r.size, 0);
            for (std::size_t k = 0; k < r.size / 2; ++k) bytes[k] = 0x21 + (at * 7 + k * 11) % 94;
            for (std::size_t k = 0; k < r.size; ++k)
                b[at + k] = static_cast<std::uint8_t>(bytes[k]);
            expected[key] = bytes;
        } else if (r.type == "slots") {
            const DocTable& slot = docTable(r.name == "followers" ? "FollowerLinkStatus"
                                                                  : "unknown slot table " + r.name);
            const std::size_t stride = slot.size.value();
            for (std::int64_t k = 0; k < written.at(r.range); ++k)
                writeFromDoc(slot, b, at + static_cast<std::size_t>(k) * stride,
                             prefix + r.name + "[" + std::to_string(k) + "].", expected);
        } else {
            FAIL(("unknown wire type " + r.type).c_str());
        }
    }
}

std::uint64_t docMagic() {
    // The magic row's meaning starts with the value (PROTOCOL.md, Header).
    std::ifstream in(rigidlift::test::testDataPath("firmware/PROTOCOL.md"));
    std::string line;
    std::smatch m;
    while (std::getline(in, line))
        if (std::regex_search(line, m, std::regex(R"(^\| magic .*\| (0x[0-9A-F]{8}):)")))
            return std::stoull(m[1], nullptr, 16);
    FAIL("no magic value in PROTOCOL.md");
    return 0;
}

constexpr std::uint64_t kHash = 0x0123456789ABCDEFull;
constexpr std::uint16_t kSender = 7;
constexpr std::uint16_t kReceiver = 1;
// The auth fields every datagram from the document carries.
constexpr std::uint64_t kDocSession = 0x0D0C5E5510A00001ull;
constexpr std::uint64_t kDocEchoSession = 0x0ECC05E5510A0002ull;
constexpr std::int64_t kDocEchoTimestamp = 0x0123000000004567ll;

// PROTOCOL.md, "Authentication", computed here with libsodium's own calls as
// the document names them, not through firmware/link_auth: the key of the
// direction kSender -> kReceiver, then the keyed BLAKE2b-128 of `covered`.
std::array<std::uint8_t, 16> docMac(std::span<const std::uint8_t> covered) {
    std::array<std::uint8_t, 32> key{};
    const std::uint64_t subkey_id = (std::uint64_t{kSender} << 16) | kReceiver;
    CHECK(crypto_kdf_derive_from_key(key.data(), key.size(), subkey_id, "rlnk-mac",
                                     rigidlift::test::testTeamKey().data()) == 0);
    std::array<std::uint8_t, 16> tag{};
    CHECK(crypto_generichash(tag.data(), tag.size(), covered.data(), covered.size(), key.data(),
                             key.size()) == 0);
    return tag;
}

const MacKey& receiverKey() {
    return rigidlift::test::testMacKey(kSender, kReceiver);
}

// The MAC over everything before it, then the CRC over everything before
// that, as a sender would after writing the other bytes.
void reseal(Bytes& b) {
    const std::size_t mac_at = b.size() - 4 - 16;
    const auto tag = docMac(std::span<const std::uint8_t>(b).first(mac_at));
    std::copy(tag.begin(), tag.end(), b.begin() + static_cast<std::ptrdiff_t>(mac_at));
    put(b, b.size() - 4,
        rigidlift::firmware::crc32c(std::span<const std::uint8_t>(b).first(b.size() - 4)), 4);
}

// The whole datagram of message `name`: header from the Header table, the
// payload from the message's table, the CRC-32C last (crc32c() is checked
// against the published vectors in test_link_protocol.cpp).
Bytes datagramFromDoc(const std::string& name, Expected& expected) {
    const DocTable& t = docTable(name);
    const std::size_t payload = t.size.value();
    Bytes b(32 + payload + 24 + 16 + 4, 0);
    const std::map<std::string, std::uint64_t> header = {
        {"magic", docMagic()},
        {"version", static_cast<std::uint64_t>(docVersion())},
        {"type", static_cast<std::uint64_t>(t.type_code.value())},
        {"flags", 1},
        {"auth_tag_length", 40},
        {"sender_id", kSender},
        {"payload_length", payload},
        {"sequence", 0xA1B2C3D4u},
        {"team_hash", kHash},
        {"timestamp", 0x7766554433221100ull},
    };
    for (const DocRow& r : docTable("Header").rows) put(b, r.offset, header.at(r.name), r.size);
    writeFromDoc(t, b, 32, "", expected);
    const std::map<std::string, std::uint64_t> auth = {
        {"session", kDocSession},
        {"echo_session", kDocEchoSession},
        {"echo_timestamp", static_cast<std::uint64_t>(kDocEchoTimestamp)},
    };
    for (const DocRow& r : docTable("AuthFields").rows)
        put(b, 32 + payload + r.offset, auth.at(r.name), r.size);
    reseal(b);
    return b;
}

// Reads every member of a decoded message through the code's table, keyed
// by the row's name (slot rows as followers[k].id), in Expected's encoding.
class Collect {
  public:
    Collect(Expected& out, std::string prefix = "") : out_(out), prefix_(std::move(prefix)) {}
    void operator()(const layout::FieldSpec&) {}
    template <std::size_t N>
    void operator()(const layout::FieldSpec& f, const std::array<double, N>& v) {
        std::vector<std::uint64_t> bits;
        for (const double x : v) bits.push_back(doubleBits(x));
        out_[key(f)] = bits;
    }
    template <std::size_t N>
    void operator()(const layout::FieldSpec& f, const std::array<char, N>& text) {
        std::vector<std::uint64_t> bytes;
        for (const char c : text) bytes.push_back(static_cast<std::uint8_t>(c));
        out_[key(f)] = bytes;
    }
    void operator()(const layout::FieldSpec& f, const double& v) { out_[key(f)] = {doubleBits(v)}; }
    void operator()(const layout::FieldSpec& f, const bool& v) { out_[key(f)] = {v ? 1u : 0u}; }
    // Integers and enums (the exact overloads above take the other types).
    template <class T>
    void operator()(const layout::FieldSpec& f, const T& v) {
        if constexpr (std::is_enum_v<T>)
            out_[key(f)] = {static_cast<std::uint64_t>(static_cast<std::underlying_type_t<T>>(v))};
        else
            out_[key(f)] = {static_cast<std::uint64_t>(v)};
    }
    template <class S, std::size_t N>
    void operator()(const layout::FieldSpec& f, const std::array<S, N>& slots,
                    const std::uint8_t& used) {
        for (std::size_t k = 0; k < N && k < used; ++k) {
            Collect c(out_, prefix_ + std::string(f.name) + "[" + std::to_string(k) + "].");
            layout::Layout<S>::fields(c, slots[k]);
        }
    }

  private:
    std::string key(const layout::FieldSpec& f) const { return prefix_ + std::string(f.name); }
    Expected& out_;
    std::string prefix_;
};

template <class T>
void roundTripFromDoc() {
    const std::string name(layout::Layout<T>::kName);
    Expected expected;
    const Bytes b = datagramFromDoc(name, expected);
    const DecodeResult r = decode(b, kHash, receiverKey());
    STRCMP_EQUAL_TEXT("ok", toString(r.status), name.c_str());
    const T* m = r.get<T>();
    CHECK_TEXT(m != nullptr, name.c_str());
    if (m == nullptr) return;
    Expected actual;
    Collect collect(actual);
    layout::Layout<T>::fields(collect, *m);
    for (const auto& [field, bits] : expected) {
        const auto it = actual.find(field);
        CHECK_TEXT(it != actual.end(), (name + "." + field + " not decoded").c_str());
        if (it != actual.end()) CHECK_TEXT(it->second == bits, (name + "." + field).c_str());
    }
    CHECK_EQUAL_TEXT(expected.size(), actual.size(), (name + ": decoded fields").c_str());
    CHECK_EQUAL(kSender, r.header.sender_id);
    CHECK_EQUAL(0xA1B2C3D4u, r.header.sequence);
    CHECK_EQUAL(0x7766554433221100, r.header.timestamp);
    CHECK_EQUAL(kDocSession, r.auth.session);
    CHECK_EQUAL(kDocEchoSession, r.auth.echo_session);
    CHECK_EQUAL(kDocEchoTimestamp, r.auth.echo_timestamp);
    // And back: the encoder writes the very bytes the document describes.
    Bytes again(kMaxDatagramSize);
    SendHeader h{kSender, 0xA1B2C3D4u, kHash, 0x7766554433221100};
    h.key = &receiverKey();
    h.auth = {kDocSession, kDocEchoSession, kDocEchoTimestamp};
    const std::size_t n = encode(*m, h, again);
    again.resize(n);
    CHECK_TEXT(again == b, (name + ": re-encoded bytes differ").c_str());
}

// ---- Every violation of the Range column ----

struct Case {
    std::string what;
    Bytes bytes;
    DecodeStatus status;
    std::size_t offset;
};

void expectCase(const Case& c) {
    const DecodeResult r = decode(c.bytes, kHash, receiverKey());
    const std::string got =
        c.what + ": " + toString(r.status) + " at " + std::to_string(r.field_offset);
    CHECK_TEXT(r.status == c.status, got.c_str());
    if (c.status != DecodeStatus::kOk) CHECK_EQUAL_TEXT(c.offset, r.field_offset, got.c_str());
}

// Cases for the rows of `table` at payload offset `base` of the valid `b`.
void violations(const DocTable& table, const Bytes& valid, std::size_t base,
                const std::string& prefix, std::vector<Case>& out) {
    const auto with = [&](std::size_t at, std::uint64_t v, std::size_t size) {
        Bytes b = valid;
        put(b, 32 + at, v, size);
        reseal(b);
        return b;
    };
    std::map<std::string, std::int64_t> values;
    std::map<std::size_t, std::uint8_t> flag_bits;  // named bits per flag byte
    for (const DocRow& r : table.rows)
        if (r.type == "flags") flag_bits[r.offset] |= static_cast<std::uint8_t>(1u << flagBit(r));
    for (const auto& [r, at, what] : placed(table, base, prefix)) {
        if (isInteger(r.type)) {
            const DocRange range = integerRange(r);
            std::uint64_t raw = 0;
            for (std::size_t k = 0; k < r.size; ++k)
                raw |= static_cast<std::uint64_t>(valid[32 + at + k]) << (8 * k);
            values[r.name] = static_cast<std::int64_t>(raw);
            const bool counts_slots = std::any_of(
                table.rows.begin(), table.rows.end(),
                [&](const DocRow& s) { return s.type == "slots" && s.range == r.name; });
            const auto value = [&](std::int64_t v, DecodeStatus s) {
                out.push_back({what + " = " + std::to_string(v),
                               with(at, static_cast<std::uint64_t>(v), r.size), s, at});
            };
            const std::int64_t tmin = docTypeMin(r.type), tmax = docTypeMax(r.type);
            if (range.lo > tmin) {
                value(range.lo - 1, DecodeStatus::kFieldOutOfRange);
                value(tmin, DecodeStatus::kFieldOutOfRange);
            }
            if (range.hi < tmax) {
                value(range.hi + 1, DecodeStatus::kFieldOutOfRange);
                value(tmax, DecodeStatus::kFieldOutOfRange);
            }
            // The range's own ends are accepted (a slot count would also
            // change which slots must be zero: its ends are the slots' cases).
            if (!counts_slots && r.type != "u64") {
                value(range.lo, DecodeStatus::kOk);
                value(range.hi, DecodeStatus::kOk);
            }
        } else if (isFloat(r.type)) {
            const std::size_t width = r.type == "f32" ? 4 : 8;
            const DocRealRange range = realRange(r);
            for (std::size_t k = 0; k < r.size / width; ++k) {
                const std::size_t c = at + width * k;
                const auto number = [&](double v, DecodeStatus s) {
                    const std::uint64_t bits =
                        width == 4 ? std::bit_cast<std::uint32_t>(static_cast<float>(v))
                                   : doubleBits(v);
                    out.push_back({what + "[" + std::to_string(k) + "] = " + std::to_string(v),
                                   with(c, bits, width), s, c});
                };
                for (const double v : {std::numeric_limits<double>::quiet_NaN(),
                                       std::numeric_limits<double>::infinity(),
                                       -std::numeric_limits<double>::infinity()})
                    number(v, DecodeStatus::kNonFiniteField);
                if (!range.ranged) continue;
                // The range's ends: in (or, open, out), and the nearest numbers
                // of the wire type beyond them (f32 rows: the ends must be
                // exact in float32, or "the end" on the wire is another number).
                const double inf = std::numeric_limits<double>::infinity();
                if (width == 4) {
                    CHECK_TEXT(static_cast<double>(static_cast<float>(range.lo)) == range.lo,
                               (what + ": range min exact in f32").c_str());
                    if (!std::isinf(range.hi))
                        CHECK_TEXT(static_cast<double>(static_cast<float>(range.hi)) == range.hi,
                                   (what + ": range max exact in f32").c_str());
                }
                const auto beyond = [&](double v, double toward) {
                    return width == 4 ? static_cast<double>(std::nextafter(
                                            static_cast<float>(v), static_cast<float>(toward)))
                                      : std::nextafter(v, toward);
                };
                const double largest = width == 4
                                           ? static_cast<double>(std::numeric_limits<float>::max())
                                           : std::numeric_limits<double>::max();
                number(range.lo,
                       range.lo_open ? DecodeStatus::kFieldOutOfRange : DecodeStatus::kOk);
                number(beyond(range.lo, -inf), DecodeStatus::kFieldOutOfRange);
                number(-largest, DecodeStatus::kFieldOutOfRange);
                if (range.lo_open) number(beyond(range.lo, inf), DecodeStatus::kOk);
                if (!std::isinf(range.hi)) {
                    number(range.hi, DecodeStatus::kOk);
                    number(beyond(range.hi, inf), DecodeStatus::kFieldOutOfRange);
                    number(largest, DecodeStatus::kFieldOutOfRange);
                } else {
                    number(largest, DecodeStatus::kOk);
                }
            }
        } else if (r.type == "chars") {
            // The first NUL of the valid text (it is half the field).
            std::size_t end = 0;
            while (end < r.size && valid[32 + at + end] != 0) ++end;
            CHECK_TEXT(end > 0 && end < r.size, "the valid text leaves NULs");
            for (const std::uint64_t v : {0x01u, 0x1Fu, 0x7Fu, 0x80u, 0xFFu}) {
                out.push_back({what + " byte 0 = " + std::to_string(v), with(at, v, 1),
                               DecodeStatus::kFieldOutOfRange, at});
                out.push_back({what + " byte " + std::to_string(end) + " = " + std::to_string(v),
                               with(at + end, v, 1), DecodeStatus::kFieldOutOfRange, at + end});
            }
            // Text after a NUL; a NUL early ends the text (valid), a full field too.
            out.push_back({what + " text after the NULs", with(at + end + 1, 'x', 1),
                           DecodeStatus::kFieldOutOfRange, at + end + 1});
            out.push_back(
                {what + " shorter", with(at + 1, 0, 1), DecodeStatus::kFieldOutOfRange, at + 2});
            out.push_back(
                {what + " empty", with(at, 0, 1), DecodeStatus::kFieldOutOfRange, at + 1});
            Bytes full = valid;
            for (std::size_t k = 0; k < r.size; ++k) full[32 + at + k] = '~';
            reseal(full);
            out.push_back({what + " filling every byte", full, DecodeStatus::kOk, 0});
        } else if (r.type == "flags") {
            if (flag_bits.count(r.offset) == 0) continue;  // each byte once
            for (int bit = 0; bit < 8; ++bit) {
                if ((flag_bits[r.offset] >> bit) & 1) continue;
                out.push_back({what + " byte, reserved bit " + std::to_string(bit),
                               with(at, valid[32 + at] | (1u << bit), 1),
                               DecodeStatus::kFieldOutOfRange, at});
            }
            flag_bits.erase(r.offset);
        } else if (r.type == "zeros") {
            for (std::size_t k = 0; k < r.size; ++k)
                for (const std::uint64_t v : {0x01u, 0x80u})
                    out.push_back({what + " byte " + std::to_string(k), with(at + k, v, 1),
                                   DecodeStatus::kFieldOutOfRange, at + k});
        } else if (r.type == "slots") {
            const DocTable& slot = docTable("FollowerLinkStatus");
            const std::size_t stride = slot.size.value();
            const std::size_t count = r.size / stride;
            const auto used = static_cast<std::size_t>(values.at(r.range));
            CHECK_TEXT(used > 0 && used < count, "the valid message uses some slots, not all");
            for (std::size_t k = 0; k < count; ++k) {
                const std::size_t slot_at = at + k * stride;
                if (k < used) {
                    violations(slot, valid, slot_at, what + "[" + std::to_string(k) + "].", out);
                    continue;
                }
                for (std::size_t j = 0; j < stride; ++j)
                    out.push_back(
                        {what + "[" + std::to_string(k) + "] (unused) byte " + std::to_string(j),
                         with(slot_at + j, 1, 1), DecodeStatus::kFieldOutOfRange, slot_at + j});
            }
            // One slot fewer counted: the last used slot must then be zero.
            Bytes fewer = valid;
            const DocRow& count_row =
                *std::find_if(table.rows.begin(), table.rows.end(),
                              [&](const DocRow& s) { return s.name == r.range; });
            put(fewer, 32 + base + count_row.offset, used - 1, count_row.size);
            reseal(fewer);
            std::size_t first_nonzero = at + (used - 1) * stride;
            while (valid[32 + first_nonzero] == 0) ++first_nonzero;
            out.push_back({r.range + " one less than the slots written", fewer,
                           DecodeStatus::kFieldOutOfRange, first_nonzero});
        }
    }
}

template <class T>
void rangeViolationsFromDoc() {
    const std::string name(layout::Layout<T>::kName);
    Expected ignored;
    const Bytes valid = datagramFromDoc(name, ignored);
    CHECK(decode(valid, kHash, receiverKey()).ok());
    std::vector<Case> cases;
    violations(docTable(name), valid, 0, name + ".", cases);
    CHECK_TEXT(!cases.empty(), name.c_str());
    for (const Case& c : cases) expectCase(c);
}

}  // namespace

TEST_GROUP(LinkLayoutDoc) {
    std::map<std::string, DocTable> tables;
    void setup() override {
        tables = readProtocolMd();
        g_doc = &tables;
    }
    void teardown() override {
        g_doc = nullptr;
        tables.clear();
    }
};

TEST(LinkLayoutDoc, EveryTableOfProtocolMdIsTheCodesTable) {
    checkAgainstDoc<Header>();
    checkAgainstDoc<AuthFields>();
    checkMessageAgainstDoc<GroundToLeader>();
    checkMessageAgainstDoc<GroundCommand>();
    checkMessageAgainstDoc<FollowerCommand>();
    checkMessageAgainstDoc<FollowerHealth>();
    checkMessageAgainstDoc<Telemetry>();
    checkAgainstDoc<FollowerLinkStatus>();
    checkMessageAgainstDoc<FollowerParams>();
    checkMessageAgainstDoc<ParamChanged>();
    checkMessageAgainstDoc<FollowerInertial>();
    // Eleven tables in the document, no more: a table the code lacks is drift too.
    CHECK_EQUAL(11u, doc().size());
    CHECK_EQUAL(32u, layout::kSize<Header>);
}

TEST(LinkLayoutDoc, TheDocumentsVersionIsTheCodes) {
    CHECK_EQUAL(docVersion(), kProtocolVersion);
    CHECK_EQUAL(docMagic(), kMagic);
}

TEST(LinkLayoutDoc, MessagesWrittenFromTheDocumentRoundTrip) {
    roundTripFromDoc<GroundToLeader>();
    roundTripFromDoc<GroundCommand>();
    roundTripFromDoc<FollowerCommand>();
    roundTripFromDoc<FollowerHealth>();
    roundTripFromDoc<Telemetry>();
    roundTripFromDoc<FollowerParams>();
    roundTripFromDoc<ParamChanged>();
    roundTripFromDoc<FollowerInertial>();
}

TEST(LinkLayoutDoc, EveryRangeViolationOfTheDocumentIsRejectedAtItsOffset) {
    rangeViolationsFromDoc<GroundToLeader>();
    rangeViolationsFromDoc<GroundCommand>();
    rangeViolationsFromDoc<FollowerCommand>();
    rangeViolationsFromDoc<FollowerHealth>();
    rangeViolationsFromDoc<Telemetry>();
    rangeViolationsFromDoc<FollowerParams>();
    rangeViolationsFromDoc<ParamChanged>();
    rangeViolationsFromDoc<FollowerInertial>();
}
