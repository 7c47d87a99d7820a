// Fuzz target: ATI Net F/T RDT datagrams (netft/rdt.hpp). Any bytes go through the record and
// request parsers; a parsed datagram must be exactly a record's or a request's length and must
// encode back to the same bytes.
#include <algorithm>
#include <cstddef>
#include <cstdint>
#include <span>

#include "fuzz_input.hpp"
#include "netft/rdt.hpp"

namespace netft = forcesense::hardware::netft;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::span<const std::uint8_t> bytes(data, size);
  const netft::RecordParse record = netft::parse_record(bytes);
  FORCESENSE_FUZZ_CHECK(!netft::to_string(record.error).empty());
  if (record.ok()) {
    FORCESENSE_FUZZ_CHECK(size == netft::record_size);
    const auto again = netft::encode_record(record.record);
    FORCESENSE_FUZZ_CHECK(std::equal(again.begin(), again.end(), data));
  } else {
    FORCESENSE_FUZZ_CHECK(size != netft::record_size);
  }
  const netft::RequestParse request = netft::parse_request(bytes);
  FORCESENSE_FUZZ_CHECK(!netft::to_string(request.error).empty());
  if (request.ok()) {
    FORCESENSE_FUZZ_CHECK(size == netft::request_size);
    const auto again = netft::encode_request(request.request);
    FORCESENSE_FUZZ_CHECK(std::equal(again.begin(), again.end(), data));
  }
  return 0;
}
