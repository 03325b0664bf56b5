set terminal pngcairo noenhanced size 800,520 font 'Sans,10'
set output "results/unseen-study/test-vote-0.5/changed_since_init_ant-dir___near-optimal.png"
set title "entries that differ from the ERK initialisation (mean over tasks), ant-dir / near-optimal"
set xlabel "step"
set ylabel "entries"
set key outside right
set grid
plot "results/unseen-study/test-vote-0.5/changed_since_init_ant-dir___near-optimal.dat" index 0 using 1:4:5 with filledcurves fs transparent solid 0.18 noborder lt 3 notitle, "results/unseen-study/test-vote-0.5/changed_since_init_ant-dir___near-optimal.dat" index 0 using 1:2 with lines lw 2 lt 3 title "harmodt-f"
