#pragma once
// Radiosonde and ERA5 sources of `sabat fetch` (internal to src/fetch).
#include "sabat/fetch/cache.hpp"
#include "sabat/fetch/fetch.hpp"

namespace sabat::fetch {

//! wyoming: one TEXT:LIST page (--station WMO number, --cycle the time);
//! igra2: a station's period-of-record archive (data-por/ID-data.txt.zip),
//! unzipped. Each checked with sabat's sounding reader before it is cached
//! or written.
FetchResult fetch_sounding(const FetchOptions& o, HttpClient& http, Cache& cache, const Log& log);

//! era5: the Climate Data Store API flow of docs/fetch.md (key from
//! $CDSAPI_URL/$CDSAPI_KEY or ~/.cdsapirc; --base-url replaces its url).
FetchResult fetch_era5(const FetchOptions& o, HttpClient& http, Cache& cache, const Log& log);

}  // namespace sabat::fetch
