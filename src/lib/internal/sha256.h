// SHA-256 (FIPS 180-4), self-contained: the provenance of a result names each
// input file by its digest. Checked against the FIPS 180-4 / NIST test vectors
// in tests/provenance_test.cc.
#ifndef ABICAL_INTERNAL_SHA256_H_
#define ABICAL_INTERNAL_SHA256_H_

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>

namespace abical {

class Sha256 {
 public:
  Sha256();
  void Update(const void* data, size_t size);
  void Update(const std::string& s) { Update(s.data(), s.size()); }
  // The digest as 64 lower-case hex digits; the object is spent after it.
  std::string HexDigest();

 private:
  void Block(const uint8_t* p);
  std::array<uint32_t, 8> h_;
  std::array<uint8_t, 64> buf_{};
  size_t used_ = 0;
  uint64_t bits_ = 0;
};

std::string Sha256Hex(const std::string& bytes);

}  // namespace abical

#endif  // ABICAL_INTERNAL_SHA256_H_
