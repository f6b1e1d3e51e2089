// Reads a CDF file with Debian's libjcdf-java (an independent, read-only CDF library) and prints
// every global attribute, every variable with its attributes and every record, in the canonical
// text of tests/products/CdfDump.hpp: doubles as the 16 hex digits of their bits, integers in
// decimal, text between quotes with \xNN escapes. Used by ctest to prove the hand-written CDF
// writer (src/products/CdfFile.cpp) bit for bit.
//   usage: java -cp jcdf.jar:DIR CdfReadBack FILE.cdf
import java.io.File;
import java.lang.reflect.Array;
import java.nio.charset.StandardCharsets;
import uk.ac.bristol.star.cdf.AttributeEntry;
import uk.ac.bristol.star.cdf.CdfContent;
import uk.ac.bristol.star.cdf.CdfReader;
import uk.ac.bristol.star.cdf.DataType;
import uk.ac.bristol.star.cdf.GlobalAttribute;
import uk.ac.bristol.star.cdf.Variable;
import uk.ac.bristol.star.cdf.VariableAttribute;

public class CdfReadBack {
  // Text as the octets of the file: jcdf decodes CDF_CHAR as UTF-8, so the string is encoded
  // back to UTF-8 and every octet outside printable ASCII is escaped.
  static String text(String s) {
    StringBuilder b = new StringBuilder("\"");
    for (byte octet : s.getBytes(StandardCharsets.UTF_8)) {
      int c = octet & 0xff;
      if (c < 0x20 || c >= 0x7f || c == '"' || c == '\\')
        b.append(String.format("\\x%02x", c));
      else
        b.append((char) c);
    }
    return b.append('"').toString();
  }

  // One value: a double's bits, an integer, or text.
  static String value(Object v) {
    if (v instanceof Double)
      return String.format("%016x", Double.doubleToRawLongBits((Double) v));
    if (v instanceof Float)
      return String.format("%08x", Float.floatToRawIntBits((Float) v));
    if (v instanceof String)
      return text((String) v);
    return v.toString();
  }

  // A raw value array of jcdf (double[], long[], String[] ...), every element.
  static String values(Object array) {
    if (!array.getClass().isArray())
      return value(array);
    StringBuilder b = new StringBuilder();
    int n = Array.getLength(array);
    for (int i = 0; i < n; i++) {
      if (i > 0)
        b.append(' ');
      b.append(value(Array.get(array, i)));
    }
    return b.toString();
  }

  static String entry(AttributeEntry e) {
    return e.getDataType().getName() + " " + values(e.getRawValue());
  }

  public static void main(String[] args) throws Exception {
    CdfContent cdf = new CdfContent(new CdfReader(new File(args[0])));
    StringBuilder out = new StringBuilder();
    for (GlobalAttribute g : cdf.getGlobalAttributes()) {
      for (AttributeEntry e : g.getEntries()) {
        if (e != null)
          out.append("global ").append(g.getName()).append(": ").append(entry(e)).append('\n');
      }
    }
    for (Variable v : cdf.getVariables()) {
      int[] dims = v.getShaper().getDimSizes();
      StringBuilder d = new StringBuilder();
      for (int i = 0; i < dims.length; i++) d.append(i > 0 ? "," : "").append(dims[i]);
      out.append("variable ")
          .append(v.getName())
          .append(": ")
          .append(v.getDataType().getName())
          .append(" dims [")
          .append(d)
          .append("] records ")
          .append(v.getRecordCount())
          .append(v.getRecordVariance() ? "" : " novary")
          .append('\n');
      for (VariableAttribute a : cdf.getVariableAttributes()) {
        AttributeEntry e = a.getEntry(v);
        if (e != null)
          out.append("  attribute ").append(a.getName()).append(": ").append(entry(e)).append('\n');
      }
      Object raw = v.createRawValueArray();
      for (int r = 0; r < v.getRecordCount(); r++) {
        v.readRawRecord(r, raw);
        out.append("  record ").append(r).append(": ").append(values(raw)).append('\n');
      }
    }
    System.out.print(out);
  }
}
