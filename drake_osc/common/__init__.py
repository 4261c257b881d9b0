"""What every layer shares: the thesis' numbers (gains, K_ad, K_f, tables), the
validation helpers that name the field, the value and what is allowed, and the
package data (models/, diagrams/)."""
