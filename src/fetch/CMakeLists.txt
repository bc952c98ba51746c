# sabat fetch (docs/fetch.md): HTTP with libcurl, SHA-256 with OpenSSL.
target_sources(sabat PRIVATE http.cpp index.cpp cache.cpp fetch.cpp)
find_package(CURL REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
target_link_libraries(sabat PRIVATE CURL::libcurl OpenSSL::Crypto)
