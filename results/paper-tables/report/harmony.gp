set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/paper-tables/report/harmony.png"
set title "averaged harmony score"
set xlabel "step"
set ylabel "harmony"
set key outside right
set grid
plot "results/paper-tables/report/harmony.dat" index 0 using 1:2 with lines lw 2 title "harmodt-f (with masks)", "results/paper-tables/report/harmony.dat" index 1 using 1:2 with lines lw 2 title "harmodt-m (with masks)"
