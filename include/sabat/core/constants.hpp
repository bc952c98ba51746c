#pragma once
// Physical constants used across sabat. SI units throughout, kelvin for
// temperatures. Each constant names its unit and its source.

namespace sabat::constants {

inline constexpr double kPi = 3.14159265358979323846;
inline constexpr double kDegToRad = kPi / 180.0;
inline constexpr double kRadToDeg = 180.0 / kPi;

// Gravity and Earth (US Standard Atmosphere 1976).
inline constexpr double kG0 = 9.80665;                 //!< [m/s^2] standard gravity (USSA-1976)
inline constexpr double kEarthRadiusUS76 = 6356766.0;  //!< [m] r0 of USSA-1976 (H = r0 Z/(r0+Z))
inline constexpr double kEarthRadiusMean =
    6371000.0;  //!< [m] mean Earth radius (IUGG), for view factor and horizon dip

// WGS84 ellipsoid (geodetic positions).
inline constexpr double kWgs84A = 6378137.0;            //!< [m] semi-major axis
inline constexpr double kWgs84F = 1.0 / 298.257223563;  //!< [-] flattening

// Thermodynamics.
inline constexpr double kStefanBoltzmann = 5.670374419e-8;  //!< [W/(m^2 K^4)] CODATA 2018
inline constexpr double kRAir =
    287.053;  //!< [J/(kg K)] specific gas constant of dry air (USSA-1976)
inline constexpr double kCpAir = 1004.5;     //!< [J/(kg K)] specific heat of air (physics.md §5)
inline constexpr double kRHelium = 2077.26;  //!< [J/(kg K)] specific gas constant of helium
inline constexpr double kCpHelium = 5193.2;  //!< [J/(kg K)] specific heat of helium at constant p
inline constexpr double kGammaHelium = 5.0 / 3.0;  //!< [-] ratio of specific heats of helium

// Sea-level reference (USSA-1976).
inline constexpr double kP0 = 101325.0;  //!< [Pa] sea-level pressure
inline constexpr double kT0 = 288.15;    //!< [K] sea-level temperature

// Unit conversions applied once, at the edges.
inline constexpr double kKnotToMps = 0.514444;      //!< [m/s per kt] (1852 m / 3600 s)
inline constexpr double kHpaToPa = 100.0;           //!< [Pa per hPa]
inline constexpr double kCelsiusToKelvin = 273.15;  //!< [K] offset

}  // namespace sabat::constants
