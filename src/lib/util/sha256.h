// SHA-256 (FIPS 180-4) through OpenSSL's EVP interface (libcrypto, which uses
// the CPU's SHA extensions where it has them): the provenance of a result
// names each input file by its digest. Checked against the FIPS 180-4 / NIST
// test vectors in tests/qa_test.cc.
#ifndef ABICAL_UTIL_SHA256_H_
#define ABICAL_UTIL_SHA256_H_

#include <cstddef>
#include <string>

#include "abical/status.h"  // Sha256Hex

struct evp_md_ctx_st;  // OpenSSL's EVP_MD_CTX

namespace abical {

class Sha256 {
 public:
  Sha256();
  ~Sha256();
  Sha256(const Sha256&) = delete;
  Sha256& operator=(const Sha256&) = delete;
  void Update(const void* data, size_t size);
  void Update(const std::string& s) { Update(s.data(), s.size()); }
  // The digest as 64 lower-case hex digits; the object is spent after it.
  std::string HexDigest();

 private:
  evp_md_ctx_st* ctx_;
};

}  // namespace abical

#endif  // ABICAL_UTIL_SHA256_H_
