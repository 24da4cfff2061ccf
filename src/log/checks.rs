//! Checks while reading: blanks per channel, a sensor stuck at its rail
//! (saturation), time going backwards and gaps longer than 3 sample periods.
