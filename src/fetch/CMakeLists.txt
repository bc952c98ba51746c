# sabat fetch (docs/fetch.md): HTTP with libcurl, SHA-256 with OpenSSL, zip with libzip.
target_sources(sabat_fetch PRIVATE http.cpp index.cpp cache.cpp fetch.cpp soundings.cpp era5.cpp)
find_package(CURL REQUIRED)
find_package(OpenSSL REQUIRED COMPONENTS Crypto)
# IGRA2 station archives are zip files (Debian libzip-dev). Through
# pkg-config: Debian's libzip CMake package refers to tools (zipcmp, ...)
# that libzip-dev does not install.
find_package(PkgConfig REQUIRED)
pkg_check_modules(LIBZIP REQUIRED IMPORTED_TARGET libzip)
target_link_libraries(sabat_fetch PRIVATE CURL::libcurl OpenSSL::Crypto PkgConfig::LIBZIP)
